// The ANS_WORKER content filter: a worker's reader gets only the batches addressed to it. Domain id 109.
#include "dds/worker_filter.h"

#include <gtest/gtest.h>

#include "dds/endpoint.h"
#include "dds/topics.h"
#include "idl/stepPubSubTypes.h"
#include "tests/dds/child_process.h"

namespace ans::dds {
namespace {
using namespace std::chrono_literals;

eprosima::fastrtps::rtps::SerializedPayload_t serialize(const msg::ObservationBatch& b) {
  msg::ObservationBatchPubSubType type;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(type.m_typeSize);
  EXPECT_TRUE(type.serialize(const_cast<msg::ObservationBatch*>(&b), &payload));
  return payload;
}

TEST(WorkerFilter, ReadsTheAddresseeFromTheSerializedBatch) {
  msg::ObservationBatch b;
  b.worker("0123456789abcdef01234567");
  b.envs().resize(1);
  const auto payload = serialize(b);
  EXPECT_TRUE(detail::payload_addressed_to(payload, "0123456789abcdef01234567"));
  EXPECT_FALSE(detail::payload_addressed_to(payload, "0123456789abcdef0123456"));   // prefix
  EXPECT_FALSE(detail::payload_addressed_to(payload, "0123456789abcdef012345678"));  // longer
  EXPECT_FALSE(detail::payload_addressed_to(payload, ""));
  eprosima::fastrtps::rtps::SerializedPayload_t truncated(8);
  std::memcpy(truncated.data, payload.data, 8);
  truncated.length = 8;
  EXPECT_FALSE(detail::payload_addressed_to(truncated, "0123456789abcdef01234567"));
}

TEST(WorkerFilter, ReaderOfOneWorkerGetsOnlyItsBatches) {
  // The server in another process (writer-side filtering applies between processes).
  test::ChildProcess server({ANS_DDS_PEER, "echo", "domain=109"});
  ASSERT_EQ(server.line(), "ready");
  DdsConfig c;
  c.domain_id = 109;
  Participant p(c);
  Writer<msg::StepRequestPubSubType> requests(p, topics::kStepRequest, profiles::kRequestWriter);
  Reader<msg::ObservationBatchPubSubType> mine(p, topics::kObservation, profiles::kObservationReader, nullptr, {},
                                                "worker-a");
  ASSERT_TRUE(requests.wait_for_matched(1, 60s));
  ASSERT_TRUE(mine.wait_for_matched(1, 60s));
  // And the peer's side of both: a request its reader gets before it knows our writer is never delivered.
  ASSERT_EQ(server.line(), "matched");
  msg::StepRequest req;
  req.env_ids({1});
  req.actions({0});
  // Each round: a batch for worker-b, then one for worker-a (the echo peer addresses batches to req.worker and
  // answers in order). Without the filter worker-b's batch would be taken first.
  msg::ObservationBatch batch;
  for (std::uint64_t i = 1; i <= 5; ++i) {
    req.worker("worker-b");
    req.request_id(100 + i);
    ASSERT_TRUE(requests.write(req));
    req.worker("worker-a");
    req.request_id(i);
    ASSERT_TRUE(requests.write(req));
    ASSERT_TRUE(mine.take_wait(batch, 5s)) << "no batch for worker-a, round " << i;
    EXPECT_EQ(batch.worker().to_string(), "worker-a");
    EXPECT_EQ(batch.request_id(), i);
  }
  EXPECT_FALSE(mine.take_wait(batch, 300ms)) << "got a batch for " << batch.worker().to_string();
  EXPECT_EQ(server.stop(), 0);
}

}  // namespace
}  // namespace ans::dds
