# eval: metrics and report units, and server + 2 workers + eval as processes (domain 150).
ans_add_test(eval_test
  SOURCES dds_eval_test.cpp
  DEPS ans_eval ans_sim_host ans_policies
  TIMEOUT 90)
target_compile_definitions(eval_test PRIVATE ANS_BIN="$<TARGET_FILE:ans>")
add_dependencies(eval_test ans)
