ans_add_test(mapping_test
  SOURCES mapper_test.cpp
  DEPS ans_mapping)
