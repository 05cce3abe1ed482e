ans_add_test(planning_test
  SOURCES planner_test.cpp
  DEPS ans_planning)
ans_add_test(guided_plan_test
  SOURCES guided_plan_test.cpp
  DEPS ans_policies)
