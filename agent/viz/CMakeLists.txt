ans_add_library(ans_viz
  SOURCES image.cpp figure.cpp
  DEPS ans_common Eigen3::Eigen
  PRIVATE_DEPS opencv_core opencv_imgproc opencv_imgcodecs opencv_videoio)
