# agent/worker: `ans agent` processes against an `ans server` (domain 151).
ans_add_test(worker_test
  SOURCES worker_kill_test.cpp
  DEPS ans_worker
  TIMEOUT 60)
target_compile_definitions(worker_test PRIVATE ANS_BIN="$<TARGET_FILE:ans>")
add_dependencies(worker_test ans)
