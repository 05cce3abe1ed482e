ans_add_library(ans_nav
  SOURCES floor.cpp top_down.cpp map_cache.cpp projection.cpp fast_marching.cpp coverage.cpp
    episode_generation.cpp
  DEPS ans_common ans_scene Eigen3::Eigen)
