ans_add_library(ans_policies
  SOURCES frontier.cpp
  DEPS ans_common Eigen3::Eigen)
