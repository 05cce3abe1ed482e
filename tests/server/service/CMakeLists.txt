# server/service tests: plain session/pool/validator logic, and the DDS adapter on domain ids 110-113, 174-182, 190,
# 214-216 (placement, late grants).
add_executable(service_worker_peer worker_peer.cpp)
target_compile_options(service_worker_peer PRIVATE ${ANS_WARNINGS})
target_link_libraries(service_worker_peer PRIVATE ans_service)

ans_add_test(service_test
  SOURCES env_pool_test.cpp sessions_test.cpp request_validator_test.cpp dds_service_test.cpp worker_kill_test.cpp
          coalescing_test.cpp addressed_join_test.cpp
  DEPS ans_service
  TIMEOUT 60)
target_compile_definitions(service_test PRIVATE ANS_SERVICE_WORKER_PEER="$<TARGET_FILE:service_worker_peer>")
add_dependencies(service_test service_worker_peer)

# SimHost on the real simulator, the Simulator's subset step, the episode catalog, the observation codec.
ans_add_test(sim_host_test
  SOURCES sim_host_test.cpp coalesced_dds_test.cpp
  DEPS ans_sim_host
  TIMEOUT 60)

# Placement under failover as a property: real `ans server` processes killed, stopped and restarted, eight clients
# of 1-3 envs (domains 214, 215).
ans_add_test(placement_test
  SOURCES placement_test.cpp
  DEPS ans_service
  TIMEOUT 300)
target_compile_definitions(placement_test PRIVATE ANS_BIN="$<TARGET_FILE:ans>")
add_dependencies(placement_test ans)
