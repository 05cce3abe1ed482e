# Learned modules (LibTorch). Skipped without LibTorch (see the top-level CMakeLists.txt).
if(NOT TORCH_FOUND)
  return()
endif()
# Only these TUs (and trainer/, tests) include LibTorch: each costs ~25 s and ~1.3 GB to compile.
ans_add_library(ans_networks
  SOURCES arch.cpp binning.cpp spatial.cpp slam_nets.cpp policy_nets.cpp runtime.cpp precision.cpp
  DEPS ans_common torch)
