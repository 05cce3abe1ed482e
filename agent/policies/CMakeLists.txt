ans_add_library(ans_policies
  SOURCES frontier.cpp planner_policy.cpp agent_stack.cpp explorer.cpp
  DEPS ans_common ans_mapping ans_planning ans_motion ans_sim Eigen3::Eigen
  PRIVATE_DEPS TBB::tbb)
