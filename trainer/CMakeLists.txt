# Training algorithms (LibTorch). Skipped without LibTorch (see the top-level CMakeLists.txt).
if(NOT TORCH_FOUND)
  return()
endif()
