# Server-side session and assignment logic (plain C++) and its DDS adapter (dds_service, worker_client).
ans_add_library(ans_service
  SOURCES env_pool.cpp sessions.cpp request_validator.cpp dds_service.cpp dds_service_control.cpp
    dds_service_steps.cpp worker_client.cpp worker_placement.cpp
  DEPS ans_common ans_dds)

# The simulator behind the service (SimulatorSeam on ans::sim::Simulator) and the named episodes both ends share.
ans_add_library(ans_sim_host
  SOURCES episode_catalog.cpp sim_host.cpp
  DEPS ans_service ans_sim ans_scene)
