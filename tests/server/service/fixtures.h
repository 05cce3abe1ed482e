#pragma once
// Shared by the server/service DDS tests: a worker participant on the test's own domain.
#include "dds/config.h"

namespace ans::service::fixtures {

inline dds::DdsConfig worker_config(int domain) {
  dds::DdsConfig c;
  c.domain_id = domain;
  c.participant_name = "test-worker";
  return c;
}

}  // namespace ans::service::fixtures
