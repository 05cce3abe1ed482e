# DDS plumbing shared by every ans process: participant, QoS profiles, typed endpoints, discovery server,
# signal handling. Depends only on common/ and the generated idl/ code.
ans_add_library(ans_dds
  SOURCES config.cpp qos.cpp participant.cpp endpoint.cpp discovery_server.cpp shutdown.cpp worker_filter.cpp
    shm_cleanup.cpp
  DEPS ans_common ans_idl fastrtps fastcdr)

# The QoS profiles travel next to the binaries (build/ans_profiles.xml); dds/qos.cpp finds them there.
configure_file(qos/ans_profiles.xml ${PROJECT_BINARY_DIR}/ans_profiles.xml COPYONLY)
install(FILES qos/ans_profiles.xml DESTINATION share/ans)
