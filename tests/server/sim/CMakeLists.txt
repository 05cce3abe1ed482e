ans_add_test(sim_test
  SOURCES collision_test.cpp simulator_test.cpp
  DEPS ans_sim ans_motion)
