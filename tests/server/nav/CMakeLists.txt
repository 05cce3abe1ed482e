ans_add_test(nav_test
  SOURCES top_down_test.cpp projection_test.cpp map_cache_test.cpp
  DEPS ans_nav)
