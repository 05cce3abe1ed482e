ans_add_test(planning_test
  SOURCES planner_test.cpp
  DEPS ans_planning)
