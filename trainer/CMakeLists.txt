# Training algorithms (LibTorch). Skipped without LibTorch (see the top-level CMakeLists.txt).
if(NOT TORCH_FOUND)
  return()
endif()
# slam_memory and metrics are plain C++; the other four TUs include LibTorch (~25 s each to compile).
ans_add_library(ans_trainer
  SOURCES runtime.cpp slam_memory.cpp metrics.cpp slam_update.cpp ppo.cpp imitation.cpp checkpoint.cpp
  DEPS ans_common ans_networks torch
  PRIVATE_DEPS TBB::tbb opencv_core opencv_imgproc opencv_imgcodecs)
