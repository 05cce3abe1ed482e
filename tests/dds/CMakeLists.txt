# DDS plumbing tests. Each test uses its own DDS domain id (100-149, table in docs/DDS.md) so ctest -j is safe.
add_executable(dds_peer dds_peer.cpp)
target_compile_options(dds_peer PRIVATE ${ANS_WARNINGS})
target_link_libraries(dds_peer PRIVATE ans_dds)

ans_add_test(dds_test
  SOURCES config_test.cpp participant_test.cpp roundtrip_test.cpp shutdown_test.cpp discovery_server_test.cpp
    security_test.cpp worker_filter_test.cpp two_hosts_test.cpp shm_cleanup_test.cpp
  DEPS ans_dds
  TIMEOUT 180)  # a failure bound: the security handshakes can take tens of seconds on a loaded machine
target_compile_definitions(dds_test PRIVATE ANS_DDS_PEER="$<TARGET_FILE:dds_peer>"
  ANS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(dds_test dds_peer)

# A worker written only against Eclipse Cyclone DDS (C, types from idlc on idl/) against `ans server`: the wire
# contract with a second vendor (domain 197, docs/DDS.md "Wire contract"). Skipped without cyclonedds-dev.
find_package(CycloneDDS QUIET)
if(CycloneDDS_FOUND)
  idlc_generate(TARGET ans_cyclone_types FILES ${PROJECT_SOURCE_DIR}/idl/control.idl ${PROJECT_SOURCE_DIR}/idl/step.idl
    DEFAULT_EXTENSIBILITY final WARNINGS no-implicit-extensibility)
  add_executable(cyclone_client cyclone/cyclone_client.c)
  target_link_libraries(cyclone_client PRIVATE ans_cyclone_types CycloneDDS::ddsc)
  ans_add_test(cyclone_test SOURCES cyclone_interop_test.cpp DEPS ans_common TIMEOUT 60)
  target_compile_definitions(cyclone_test PRIVATE ANS_BIN="$<TARGET_FILE:ans>"
    ANS_CYCLONE_CLIENT="$<TARGET_FILE:cyclone_client>")
  add_dependencies(cyclone_test cyclone_client ans)
else()
  message(STATUS "Cyclone DDS not found: the second-vendor interop test (cyclone_test) is skipped")
endif()
