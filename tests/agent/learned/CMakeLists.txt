if(NOT TORCH_FOUND)
  return()
endif()
ans_add_test(learned_test
  SOURCES inputs_test.cpp expert_test.cpp ans_agent_test.cpp
  DEPS ans_learned ans_policies ans_sim
  TIMEOUT 180)
