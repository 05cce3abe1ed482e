ans_add_test(sim_test
  SOURCES collision_test.cpp simulator_test.cpp scene_set_test.cpp habitat_dataset_test.cpp mesh_folder_test.cpp
  DEPS ans_sim ans_motion)
# Its own binary: it replaces the global operator new to count allocations.
ans_add_test(sim_allocation_test
  SOURCES allocation_test.cpp
  DEPS ans_sim ans_motion)
