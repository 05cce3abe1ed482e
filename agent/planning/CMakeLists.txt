ans_add_library(ans_planning
  SOURCES planner.cpp
  DEPS ans_nav)
