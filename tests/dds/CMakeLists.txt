# DDS plumbing tests. Each test uses its own DDS domain id (100-149, table in docs/DDS.md) so ctest -j is safe.
add_executable(dds_peer dds_peer.cpp)
target_compile_options(dds_peer PRIVATE ${ANS_WARNINGS})
target_link_libraries(dds_peer PRIVATE ans_dds)

ans_add_test(dds_test
  SOURCES config_test.cpp participant_test.cpp roundtrip_test.cpp shutdown_test.cpp discovery_server_test.cpp
    security_test.cpp worker_filter_test.cpp two_hosts_test.cpp
  DEPS ans_dds
  TIMEOUT 60)
target_compile_definitions(dds_test PRIVATE ANS_DDS_PEER="$<TARGET_FILE:dds_peer>"
  ANS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(dds_test dds_peer)
