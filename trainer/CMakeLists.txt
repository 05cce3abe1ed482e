# Training algorithms (LibTorch). Skipped without LibTorch (see the top-level CMakeLists.txt).
if(NOT TORCH_FOUND)
  return()
endif()
# slam_memory, metrics and streams are plain C++; the other TUs include LibTorch (~25 s each to compile).
ans_add_library(ans_trainer
  SOURCES runtime.cpp slam_memory.cpp metrics.cpp streams.cpp slam_update.cpp ppo.cpp imitation.cpp checkpoint.cpp
    learner.cpp report.cpp
  DEPS ans_common ans_networks torch
  PRIVATE_DEPS TBB::tbb opencv_core opencv_imgproc opencv_imgcodecs nlohmann_json::nlohmann_json)

# Data-parallel trainers: c10d's ProcessGroupGloo (in libtorch_cpu) needs Gloo's headers (Debian: libgloo-dev; a
# LibTorch from pytorch.org ships them in its include/).
find_path(ANS_GLOO_INCLUDE_DIR gloo/context.h HINTS ${TORCH_INCLUDE_DIRS})
if(NOT ANS_GLOO_INCLUDE_DIR)
  message(FATAL_ERROR "ans: Gloo headers (gloo/context.h) not found: install libgloo-dev (scripts/install-deps.sh)")
endif()
ans_add_library(ans_trainer_distributed
  SOURCES distributed/collective.cpp
  DEPS ans_common torch)
target_include_directories(ans_trainer_distributed PRIVATE ${ANS_GLOO_INCLUDE_DIR})
target_compile_definitions(ans_trainer_distributed PRIVATE USE_C10D_GLOO)

# The trainer process's DDS side (sample intake, weight broadcast) and its main loop.
ans_add_library(ans_trainer_service
  SOURCES service/intake.cpp service/weights_publisher.cpp service/trainer_run.cpp
  DEPS ans_trainer ans_trainer_distributed ans_trainer_link ans_dds
  PRIVATE_DEPS nlohmann_json::nlohmann_json)
