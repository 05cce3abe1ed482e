# eval: metrics and report units, and `ans` processes over DDS: server + 2 workers + eval (domain 150), PointGoal
# eval (172), eval failover (194), habitat-layout dataset server + eval (186), eval on a server with
# another camera (187).
ans_add_test(eval_test
  SOURCES dds_eval_test.cpp pointgoal_eval_test.cpp compare_test.cpp eval_failover_test.cpp habitat_layout_test.cpp
  DEPS ans_eval ans_sim_host ans_policies ans_service opencv_core opencv_imgcodecs
  TIMEOUT 120)
target_compile_definitions(eval_test PRIVATE ANS_BIN="$<TARGET_FILE:ans>")
add_dependencies(eval_test ans)
