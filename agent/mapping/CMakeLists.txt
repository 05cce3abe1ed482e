ans_add_library(ans_mapping
  SOURCES mapper.cpp
  DEPS ans_nav)
