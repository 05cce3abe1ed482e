// Observation batches across two processes: this test sends step requests, tests/dds/dds_peer echoes batches.
// Domain id 103.
#include <gtest/gtest.h>

#include "dds/endpoint.h"
#include "dds/topics.h"
#include "idl/stepPubSubTypes.h"
#include "tests/dds/child_process.h"

namespace ans::dds {
namespace {
using namespace std::chrono_literals;

TEST(TwoProcesses, ObservationBatchRoundTrip) {
  test::ChildProcess peer({ANS_DDS_PEER, "echo", "domain=103"});
  ASSERT_EQ(peer.line(), "ready");
  DdsConfig c;
  c.domain_id = 103;
  Participant p(c);
  Writer<msg::StepRequestPubSubType> requests(p, topics::kStepRequest, profiles::kRequestWriter);
  Reader<msg::ObservationBatchPubSubType> obs(p, topics::kObservation, profiles::kObservationReader);
  ASSERT_TRUE(requests.wait_for_matched(1, 60s));
  ASSERT_TRUE(obs.wait_for_matched(1, 60s));
  // And the peer's side of both: a request its reader gets before it knows our writer is never delivered.
  ASSERT_EQ(peer.line(), "matched");

  msg::StepRequest req;
  req.worker(p.guid_prefix());
  req.env_ids({5, 6, 7, 8});
  msg::ObservationBatch batch;
  for (std::uint64_t i = 1; i <= 20; ++i) {
    req.request_id(i);
    req.seq(i);
    req.actions({0, 1, 2, static_cast<std::uint8_t>(i % 3)});
    ASSERT_TRUE(requests.write(req));
    ASSERT_TRUE(obs.take_wait(batch, 5s)) << "no batch for request " << i;
    EXPECT_EQ(batch.request_id(), i);
    ASSERT_EQ(batch.envs().size(), 4u);
    EXPECT_EQ(batch.envs()[3].env_id(), 8u);
    EXPECT_EQ(batch.envs()[3].rgb()[0], i % 3);
    EXPECT_EQ(batch.envs()[2].depth_mm()[100], i);
  }
  EXPECT_EQ(peer.stop(), 0);
}

}  // namespace
}  // namespace ans::dds
