#include "agent/worker/trainer_wire.h"

#include <gtest/gtest.h>

#include <cmath>

#include "common/error.h"
#include "tests/trainer/blob.h"
#include "tests/trainer/samples.h"

namespace ans::worker::wire {
namespace {

TEST(TrainerWire, StepSampleRoundTrips) {
  const learned::StepSample s = test::step_sample(3, 9, 4, 128, 64);
  msg::StepSampleMsg m;
  to_msg(s, m);
  EXPECT_EQ(m.frame_side(), 128);
  EXPECT_EQ(m.vision_range(), 64);
  learned::StepSample back;
  ASSERT_FALSE(from_msg(m, back));
  EXPECT_EQ(back.rgb, s.rgb);
  EXPECT_EQ(back.proj_bits, s.proj_bits);
  EXPECT_EQ(back.step, 4);
  EXPECT_EQ(back.episode, 9u);
  EXPECT_EQ(back.expert_action, s.expert_action);
  EXPECT_FLOAT_EQ(static_cast<float>(back.odometry.theta), static_cast<float>(s.odometry.theta));
  // A paper step sample on the wire: frame + bits + ~70 bytes.
  EXPECT_LT(payload_bytes(m), 49152u + 1024u + 100u);
}

TEST(TrainerWire, GlobalSampleAtPaperSizeFits) {
  const learned::GlobalSample g = test::global_sample(1, 2, 3, true, 4, 240);
  msg::GlobalSampleMsg m;
  to_msg(g, m);
  learned::GlobalSample back;
  ASSERT_FALSE(from_msg(m, back));
  EXPECT_EQ(back.maps.size(), 460800u);
  EXPECT_TRUE(back.done);
  EXPECT_EQ(back.weights_version, 4u);
}

TEST(TrainerWire, OversizeSampleIsRefusedAtTheSender) {
  learned::GlobalSample g = test::global_sample(1, 2, 3, false, 0, 256);  // G = 256 > the IDL bound
  msg::GlobalSampleMsg m;
  EXPECT_THROW(to_msg(g, m), ans::Error);
}

TEST(TrainerWire, MalformedMessagesAreRejectedWithAReason) {
  msg::StepSampleMsg m;
  to_msg(test::step_sample(0, 1, 1), m);
  learned::StepSample s;
  auto bad = m;
  bad.rgb().resize(100);
  EXPECT_NE(from_msg(bad, s).value_or("").find("frame side"), std::string::npos);
  bad = m;
  bad.proj_bits().resize(10);
  EXPECT_NE(from_msg(bad, s).value_or("").find("vision range"), std::string::npos);
  bad = m;
  bad.expert_action(7);
  EXPECT_NE(from_msg(bad, s).value_or("").find("expert action"), std::string::npos);
  bad = m;
  bad.odom_dx_m(std::nanf(""));
  EXPECT_NE(from_msg(bad, s).value_or("").find("odometry"), std::string::npos);
  bad = m;
  bad.step(-1);
  EXPECT_TRUE(from_msg(bad, s));

  msg::GlobalSampleMsg g;
  to_msg(test::global_sample(0, 1, 1), g);
  learned::GlobalSample gs;
  auto gb = g;
  gb.G(31);
  EXPECT_NE(from_msg(gb, gs).value_or("").find("G = 31"), std::string::npos);
  gb = g;
  gb.orientation_bin(72);
  EXPECT_NE(from_msg(gb, gs).value_or("").find("orientation"), std::string::npos);
  gb = g;
  gb.reward(INFINITY);
  EXPECT_TRUE(from_msg(gb, gs));
}

TEST(WeightsAssembler, ReassemblesInAnyOrderAndChecksCrc) {
  const std::string blob = test::blob_for(3);
  auto chunks = chunk_weights("slam", 3, blob);
  ASSERT_EQ(chunks.size(), 3u);
  WeightsAssembler a;
  EXPECT_FALSE(a.add(chunks[2]));
  EXPECT_FALSE(a.add(chunks[0]));
  EXPECT_FALSE(a.add(chunks[0]));  // duplicate ignored
  auto done = a.add(chunks[1]);
  ASSERT_TRUE(done);
  EXPECT_EQ(done->bytes, blob);
  EXPECT_EQ(a.delivered_version("slam"), 3u);
  EXPECT_FALSE(a.add(chunks[0]));  // already delivered: a transient-local replay

  auto corrupt = chunk_weights("global", 1, blob);
  corrupt[1].data()[5] ^= 1;
  std::string note;
  WeightsAssembler b;
  b.add(corrupt[0], &note);
  b.add(corrupt[1], &note);
  EXPECT_FALSE(b.add(corrupt[2], &note));
  EXPECT_NE(note.find("crc32"), std::string::npos);
}

TEST(WeightsAssembler, NewerVersionDropsTheIncompleteOne) {
  auto v1 = chunk_weights("local", 1, test::blob_for(1));
  auto v2 = chunk_weights("local", 2, test::blob_for(2));
  WeightsAssembler a;
  std::string note;
  a.add(v1[0], &note);
  a.add(v2[0], &note);
  EXPECT_NE(note.find("dropped incomplete"), std::string::npos);
  EXPECT_FALSE(a.add(v1[1], &note));  // older than the one in flight
  a.add(v2[1]);
  auto done = a.add(v2[2]);
  ASSERT_TRUE(done);
  EXPECT_EQ(done->version, 2u);
}

TEST(WeightsAssembler, WrongChunkSizesAreRejected) {
  auto c = chunk_weights("slam", 1, test::blob_for(1));
  c[0].data().resize(100);
  std::string note;
  WeightsAssembler a;
  EXPECT_FALSE(a.add(c[0], &note));
  EXPECT_NE(note.find("expected 262144"), std::string::npos);
  auto d = chunk_weights("slam", 1, test::blob_for(1));
  d[1].chunk_count(9);
  EXPECT_FALSE(a.add(d[1], &note));
  EXPECT_NE(note.find("malformed"), std::string::npos);
}

}  // namespace
}  // namespace ans::worker::wire
