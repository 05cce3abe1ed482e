# The agent side over DDS: a worker's environments on a server as an EnvBackend for the shared episode loop.
ans_add_library(ans_worker
  SOURCES dds_envs.cpp
  DEPS ans_policies ans_service)
