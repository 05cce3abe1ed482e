ans_add_library(ans_mapping
  SOURCES mapper.cpp scan_match.cpp
  DEPS ans_nav)
