ans_add_library(ans_sim
  SOURCES collision.cpp
  DEPS ans_common Eigen3::Eigen
  PRIVATE_DEPS opencv_core opencv_imgproc)
