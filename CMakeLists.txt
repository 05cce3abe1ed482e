cmake_minimum_required(VERSION 3.25)
project(ans VERSION 0.1.0 LANGUAGES C CXX)

# Release by default: the simulator and renderer are useless slow.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

option(ANS_BUILD_TESTS "Build the tests" ON)
option(ANS_BUILD_BENCHMARKS "Build the Google Benchmark suite" ON)
option(ANS_WERROR "Treat warnings as errors" OFF)
# scripts/fuzz.sh: clang, its own build folder; tests/fuzz targets link libFuzzer (the sanitizers come with the flags).
set(ANS_TEST_TIMEOUT_SCALE 1 CACHE STRING "Multiplies every test's ctest timeout (sanitizer builds: 5)")
option(ANS_FUZZ "Build tests/fuzz as libFuzzer targets (clang)" OFF)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(AnsHelpers)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(TBB REQUIRED)
find_package(embree 3 REQUIRED)
find_package(assimp REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs videoio)
find_package(ZLIB REQUIRED)
find_package(CHOLMOD REQUIRED)
find_package(fastcdr REQUIRED)
find_package(fastrtps REQUIRED)
find_package(Threads REQUIRED)
find_package(muparser REQUIRED)  # user-defined motion effects (server/motion/expression.h)

# LibTorch is optional: without it agent/networks and trainer/ are skipped. Another LibTorch (e.g. a CUDA build,
# cxx11 ABI) is picked up through CMAKE_PREFIX_PATH.
find_package(Torch QUIET)
if(TORCH_FOUND)
  message(STATUS "ans: LibTorch ${Torch_VERSION} found: building agent/networks and trainer/")
else()
  message(STATUS "ans: LibTorch not found: skipping agent/networks and trainer/ (install libtorch-dev or set CMAKE_PREFIX_PATH)")
endif()

if(ANS_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
endif()

# Layers, bottom to top; nothing below includes anything above.
add_subdirectory(common)
add_subdirectory(idl)
add_subdirectory(dds)
add_subdirectory(server)
add_subdirectory(agent)
add_subdirectory(eval)
add_subdirectory(trainer)
add_subdirectory(calib)
add_subdirectory(apps)

if(ANS_BUILD_TESTS)
  add_subdirectory(tests)
endif()

# Shipped models (`--weights NAME`): found at <prefix>/share/ans/models/NAME after an install.
install(DIRECTORY models/ DESTINATION share/ans/models)
