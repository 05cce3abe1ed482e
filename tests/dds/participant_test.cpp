// In-process participant tests. Domain ids 100-102 (see docs/DDS.md for the test id ranges).
#include "dds/participant.h"

#include <gtest/gtest.h>

#include <fastdds/dds/domain/DomainParticipant.hpp>

#include "dds/endpoint.h"
#include "dds/qos.h"
#include "dds/topics.h"
#include "idl/controlPubSubTypes.h"
#include "idl/stepPubSubTypes.h"

namespace ans::dds {
namespace {
using namespace std::chrono_literals;
namespace fdds = eprosima::fastdds::dds;

DdsConfig test_config(int domain, const std::string& name) {
  DdsConfig c;
  c.domain_id = domain;
  c.participant_name = name;
  return c;
}

TEST(QosProfiles, XmlValuesReachTheEndpoints) {
  Participant p(test_config(100, "qos"));
  Writer<msg::ObservationBatchPubSubType> obs(p, topics::kObservation, profiles::kObservationWriter);
  Reader<msg::StepRequestPubSubType> req(p, topics::kStepRequest, profiles::kRequestReader);
  const fdds::DataWriterQos wq = obs.get()->get_qos();
  EXPECT_EQ(wq.reliability().kind, fdds::RELIABLE_RELIABILITY_QOS);
  EXPECT_EQ(wq.history().kind, fdds::KEEP_LAST_HISTORY_QOS);
  EXPECT_EQ(wq.history().depth, 1);
  // One batch per worker's own topic: bounds the data-sharing pool; write() never waits (docs/DDS.md).
  EXPECT_EQ(wq.resource_limits().max_samples, 1);
  EXPECT_EQ(wq.reliability().max_blocking_time, eprosima::fastrtps::Duration_t(0, 0));
  EXPECT_EQ(wq.liveliness().kind, fdds::AUTOMATIC_LIVELINESS_QOS);
  // The per-step topics have no lease (a finite one wakes the reader's event thread per fragment, docs/DDS.md);
  // the control topic keeps 1 s, which is what notices a dead worker.
  EXPECT_EQ(wq.liveliness().lease_duration, eprosima::fastrtps::c_TimeInfinite);
  EXPECT_EQ(wq.data_sharing().kind(), fdds::AUTO);
  const fdds::DataReaderQos rq = req.get()->get_qos();
  EXPECT_EQ(rq.history().depth, 128);
  EXPECT_EQ(rq.liveliness().lease_duration, eprosima::fastrtps::c_TimeInfinite);
  Reader<msg::EpisodeControlPubSubType> ctl(p, topics::kControl, profiles::kControlReader);
  EXPECT_EQ(ctl.get()->get_qos().liveliness().lease_duration.seconds, 1);
  const fdds::DomainParticipantQos pq = p.get()->get_qos();
  EXPECT_EQ(pq.wire_protocol().builtin.discovery_config.leaseDuration.seconds, 1);  // 1.5 s (docs/DDS.md)
  EXPECT_EQ(pq.wire_protocol().builtin.discovery_config.leaseDuration.nanosec, 500000000u);
  EXPECT_FALSE(pq.transport().use_builtin_transports);
  EXPECT_EQ(pq.transport().user_transports.size(), 2u);
}

TEST(QosProfiles, BoundedTypesAllowDataSharing) {
  EXPECT_TRUE(msg::StepRequestPubSubType().is_bounded());
  EXPECT_TRUE(msg::ObservationBatchPubSubType().is_bounded());
  // Fast DDS 2.9 offers data-sharing only to unkeyed types; each worker has its own observation topic.
  EXPECT_FALSE(msg::ObservationBatchPubSubType().m_isGetKeyDefined);
}

TEST(Participant, GuidPrefixIsHexAndMatchesWhatPeersSee) {
  Participant a(test_config(101, "a"));
  Participant b(test_config(101, "b"));
  EXPECT_EQ(a.guid_prefix().size(), kGuidPrefixHexChars);
  EXPECT_NE(a.guid_prefix(), b.guid_prefix());

  Writer<msg::StepRequestPubSubType> w(a, topics::kStepRequest, profiles::kRequestWriter);
  Reader<msg::StepRequestPubSubType> r(b, topics::kStepRequest, profiles::kRequestReader);
  ASSERT_TRUE(w.wait_for_matched(1, 5s));
  msg::StepRequest out;
  out.worker(a.guid_prefix());
  out.request_id(7);
  out.env_ids({3, 4});
  out.actions({msg::kActionForward, msg::kActionTurnLeft});
  ASSERT_TRUE(w.write(out));
  msg::StepRequest in;
  std::string sender;
  ASSERT_TRUE(r.take_wait(in, 5s, &sender));
  EXPECT_EQ(sender, a.guid_prefix());
  EXPECT_EQ(in.request_id(), 7u);
  EXPECT_EQ(in.env_ids(), out.env_ids());
  EXPECT_EQ(in.actions(), out.actions());
}

TEST(Participant, RejectsBadConfigBeforeTouchingDds) {
  DdsConfig c = test_config(233, "bad");
  EXPECT_THROW(Participant{c}, Error);
}

// Fast DDS checks only the serialized size against the type's maximum: a list slightly over its bound still goes
// out (alignment slack), so receivers validate list lengths themselves (server/service/request_validator.h).
TEST(Writer, FarOversizeBoundedPayloadIsRefused) {
  Participant p(test_config(102, "oversize"));
  Writer<msg::StepRequestPubSubType> w(p, topics::kStepRequest, profiles::kRequestWriter);
  msg::StepRequest big;
  big.env_ids(std::vector<uint32_t>(100 * msg::kMaxEnvsPerBatch, 0));
  big.actions(std::vector<uint8_t>(100 * msg::kMaxEnvsPerBatch, 0));
  EXPECT_FALSE(w.write(big));
}

}  // namespace
}  // namespace ans::dds
