ans_add_test(viz_test
  SOURCES figure_test.cpp image_test.cpp
  DEPS ans_viz)
