if(NOT TORCH_FOUND)
  return()
endif()
ans_add_test(trainer_test
  SOURCES slam_memory_test.cpp metrics_test.cpp ppo_test.cpp training_test.cpp
  DEPS ans_trainer
  TIMEOUT 120)
