ans_add_test(mapping_test
  SOURCES mapper_test.cpp scan_match_test.cpp
  DEPS ans_mapping)
