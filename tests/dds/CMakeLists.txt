# DDS plumbing tests. Each test uses its own DDS domain id (100-149, table in docs/DDS.md) so ctest -j is safe.
ans_add_test(dds_test
  SOURCES config_test.cpp participant_test.cpp
  DEPS ans_dds
  TIMEOUT 60)
