# agent/worker: `ans agent` processes against `ans server`s (domains 151-154, 192-193, docs/DDS.md).
ans_add_test(worker_test
  SOURCES worker_kill_test.cpp discovery_security_test.cpp slow_worker_test.cpp failover_test.cpp
  DEPS ans_worker
  TIMEOUT 60)
target_compile_definitions(worker_test PRIVATE ANS_BIN="$<TARGET_FILE:ans>" ANS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(worker_test ans)
# DdsEnvs against an in-process DdsService (domain 166).
ans_add_test(dds_envs_test SOURCES dds_envs_test.cpp DEPS ans_worker TIMEOUT 60)
# `ans agent --policy ans` against `ans server` (domain 167), `ans eval --policy ans` vs explore (169); needs the
# learned agent (LibTorch).
if(TORCH_FOUND)
  ans_add_test(learned_worker_test SOURCES learned_worker_test.cpp DEPS ans_common nlohmann_json::nlohmann_json TIMEOUT 120)
  target_compile_definitions(learned_worker_test PRIVATE ANS_BIN="$<TARGET_FILE:ans>")
  add_dependencies(learned_worker_test ans)
endif()
