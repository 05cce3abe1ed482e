// Test helper process: a trainer-side weights publisher. `trainer_peer DOMAIN N` publishes model "slam" versions
// 1..N (blob_for(version), 3 chunks each) on ans_weights, prints "published N", and stays until SIGTERM so late
// joiners can read the transient-local history.
#include <chrono>
#include <cstdio>
#include <string>

#include "dds/participant.h"
#include "dds/shutdown.h"
#include "tests/trainer/blob.h"
#include "trainer/service/weights_publisher.h"

int main(int argc, char** argv) {
  if (argc != 3) return 2;
  ans::dds::ShutdownSignal signals;
  ans::dds::DdsConfig c;
  c.domain_id = std::stoi(argv[1]);
  c.transport.shm = false;
  c.transport.data_sharing = false;
  ans::dds::Participant p(c);
  ans::trainer::WeightsPublisher pub(p);
  const int n = std::stoi(argv[2]);
  for (int v = 1; v <= n; ++v) pub.publish("slam", v, ans::test::blob_for(v));
  std::printf("published %d\n", n);
  std::fflush(stdout);
  while (!ans::dds::ShutdownSignal::wait_for(std::chrono::milliseconds(200))) {
  }
  return 0;
}
