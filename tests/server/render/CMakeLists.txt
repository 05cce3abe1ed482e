ans_add_test(ans_render_tests
  SOURCES camera_test.cpp depth_test.cpp
  DEPS ans_render)
