ans_add_test(common_test
  SOURCES geometry_test.cpp files_test.cpp text_test.cpp
  DEPS ans_common)
