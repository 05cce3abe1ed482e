ans_add_test(policies_test
  SOURCES frontier_test.cpp explorer_test.cpp agent_stack_test.cpp
  DEPS ans_policies)
