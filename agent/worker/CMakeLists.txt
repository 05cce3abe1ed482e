# The agent side over DDS: a worker's environments on a server as an EnvBackend for the shared episode loop.
ans_add_library(ans_worker
  SOURCES dds_envs.cpp
  DEPS ans_policies ans_service)
# A learning worker's link to the trainer (samples out, weights in); no LibTorch.
ans_add_library(ans_trainer_link SOURCES trainer_link.cpp trainer_wire.cpp DEPS ans_dds ans_idl PRIVATE_DEPS ZLIB::ZLIB)
