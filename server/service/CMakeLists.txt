# Server-side session and assignment logic (plain C++) and its DDS adapter (dds_service, worker_client).
ans_add_library(ans_service
  SOURCES env_pool.cpp sessions.cpp request_validator.cpp dds_service.cpp worker_client.cpp
  DEPS ans_common ans_dds)
