ans_add_test(nav_test
  SOURCES top_down_test.cpp projection_test.cpp map_cache_test.cpp fast_marching_test.cpp coverage_test.cpp
    episode_generation_test.cpp
  DEPS ans_nav)
