ans_add_test(sim_test
  SOURCES collision_test.cpp
  DEPS ans_sim)
