#include "trainer/streams.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "common/error.h"
#include "server/nav/projection.h"
#include "tests/trainer/samples.h"

namespace ans::trainer {
namespace {

using test::global_sample;
using test::step_sample;

std::vector<std::uint8_t> pack(const std::vector<float>& cells) {
  std::vector<std::uint8_t> bits((cells.size() + 7) / 8, 0);
  for (std::size_t k = 0; k < cells.size(); ++k)
    if (cells[k] > 0.5f) bits[k >> 3] |= static_cast<std::uint8_t>(1u << (k & 7));
  return bits;
}

// A room-like depth image: a wall 1.2-3 m away that varies across the view, a floor below it.
std::vector<float> depth_image(int W, int H) {
  std::vector<float> d(static_cast<std::size_t>(W) * H);
  for (int r = 0; r < H; ++r)
    for (int c = 0; c < W; ++c)
      d[r * W + c] = r > H * 3 / 4 ? 0.8f + 0.01f * (H - r) : 1.2f + 1.8f * static_cast<float>(std::abs(std::sin(c * 0.07)));
  return d;
}

TEST(CropProjectionBits, TheNearPartOfTheServersProjectionIsTheSmallerProjection) {
  nav::ProjectionConfig wide, narrow;
  narrow.vision_range = 32;
  const auto depth = depth_image(wide.width, wide.height);
  std::vector<float> a(2 * 64 * 64), b(2 * 32 * 32);
  nav::DepthProjector(wide).project(depth, a);
  nav::DepthProjector(narrow).project(depth, b);
  const auto want = pack(b);
  ASSERT_GT(std::count(b.begin(), b.end(), 1.0f), 50) << "the scene must fill part of the near patch";
  EXPECT_EQ(crop_projection_bits(pack(a), 64, 32), want);
  EXPECT_EQ(crop_projection_bits(want, 32, 32), want);
  EXPECT_THROW(crop_projection_bits(pack(a), 64, 31), Error);
}

TEST(StepStreams, PairsConsecutiveStepsOfOneEpisode) {
  StepStreams s(5, 16);
  std::vector<std::pair<int, int>> pairs;
  auto on = [&](const learned::StepSample& a, const learned::StepSample& b) {
    EXPECT_EQ(a.episode, b.episode);
    pairs.emplace_back(a.step, b.step);
  };
  for (int k = 0; k < 4; ++k) s.add("w1", step_sample(0, 7, k), on);
  EXPECT_EQ(pairs, (std::vector<std::pair<int, int>>{{0, 1}, {1, 2}, {2, 3}}));
}

TEST(StepStreams, AGapBreaksThePairNotTheStream) {
  StepStreams s(5, 16);
  std::vector<std::pair<int, int>> pairs;
  auto on = [&](const learned::StepSample& a, const learned::StepSample& b) { pairs.emplace_back(a.step, b.step); };
  for (int k : {0, 1, 3, 4, 5}) s.add("w1", step_sample(0, 7, k), on);  // step 2 lost
  EXPECT_EQ(pairs, (std::vector<std::pair<int, int>>{{0, 1}, {3, 4}, {4, 5}}));
  EXPECT_EQ(s.stats().pair_breaks, 1u);
}

TEST(StepStreams, NewEpisodeAndOtherStreamsDoNotPair) {
  StepStreams s(5, 16);
  int pairs = 0;
  auto on = [&](const learned::StepSample&, const learned::StepSample&) { ++pairs; };
  s.add("w1", step_sample(0, 1, 5), on);
  s.add("w1", step_sample(0, 2, 6), on);  // another episode with a step number that would follow
  s.add("w2", step_sample(0, 2, 7), on);  // another worker, same env slot
  s.add("w1", step_sample(1, 2, 7), on);  // another env of the same worker
  EXPECT_EQ(pairs, 0);
  s.add("w1", step_sample(0, 2, 7), on);
  EXPECT_EQ(pairs, 1);
}

TEST(StepStreams, SupervisionlessStepIsNotPairedButKeepsTheChain) {
  StepStreams s(5, 16);
  std::vector<int> curr;
  auto on = [&](const learned::StepSample&, const learned::StepSample& b) { curr.push_back(b.step); };
  s.add("w", step_sample(0, 1, 0), on);
  auto no_gt = step_sample(0, 1, 1);
  no_gt.has_supervision = false;
  s.add("w", no_gt, on);
  s.add("w", step_sample(0, 1, 2), on);
  EXPECT_EQ(curr, (std::vector<int>{2}));
}

TEST(StepStreams, LocalSequencesAreInOrderAndResetAfterAGap) {
  StepStreams s(3, 16);
  auto none = [](const learned::StepSample&, const learned::StepSample&) {};
  for (int k = 0; k < 6; ++k) s.add("w", step_sample(0, 1, k), none);
  ASSERT_EQ(s.ready_streams(), 1u);
  EXPECT_TRUE(s.backlog());  // two sequences of one stream: update before the second
  auto a = s.take(8);
  ASSERT_EQ(a.size(), 1u);
  EXPECT_TRUE(a[0].reset);
  EXPECT_EQ(a[0].steps.front().step, 0);
  EXPECT_EQ(a[0].steps.back().step, 2);
  auto b = s.take(8);
  ASSERT_EQ(b.size(), 1u);
  EXPECT_FALSE(b[0].reset);  // continues: the trainer's GRU state carries over
  EXPECT_EQ(b[0].steps.front().step, 3);
  for (int k : {7, 8, 9}) s.add("w", step_sample(0, 1, k), none);  // step 6 lost
  auto c = s.take(8);
  ASSERT_EQ(c.size(), 1u);
  EXPECT_TRUE(c[0].reset);
  EXPECT_EQ(c[0].steps.front().step, 7);
}

TEST(StepStreams, FullSequenceQueueDropsAndBreaksTheChain) {
  StepStreams s(1, 2);
  auto none = [](const learned::StepSample&, const learned::StepSample&) {};
  for (int k = 0; k < 4; ++k) s.add("w", step_sample(0, 1, k), none);
  EXPECT_EQ(s.stats().sequences, 4u);
  EXPECT_EQ(s.stats().sequences_dropped, 2u);
}

TEST(GlobalColumns, StringsOneEpisodeIntoColumnsWithBootstrap) {
  GlobalColumns c(3);
  EXPECT_FALSE(c.add("w", global_sample(0, 1, 0)));
  EXPECT_FALSE(c.add("w", global_sample(0, 1, 1)));
  EXPECT_FALSE(c.add("w", global_sample(0, 1, 2)));  // waits for the state after decision 2
  auto col = c.add("w", global_sample(0, 1, 3));
  ASSERT_TRUE(col);
  ASSERT_EQ(col->steps.size(), 3u);
  EXPECT_EQ(col->steps[0].decision, 0);
  EXPECT_EQ(col->steps[2].decision, 2);
  ASSERT_TRUE(col->bootstrap);
  EXPECT_EQ(col->bootstrap->decision, 3);
  // Decision 3 starts the next column.
  EXPECT_FALSE(c.add("w", global_sample(0, 1, 4)));
  auto next = c.add("w", global_sample(0, 1, 5, /*done=*/true));
  ASSERT_TRUE(next);  // ended the episode: no bootstrap needed
  EXPECT_EQ(next->steps.front().decision, 3);
  EXPECT_FALSE(next->bootstrap);
}

TEST(GlobalColumns, ContinuesAcrossEpisodesAfterDone) {
  GlobalColumns c(3);
  c.add("w", global_sample(0, 1, 0));
  c.add("w", global_sample(0, 1, 1, true));
  EXPECT_FALSE(c.add("w", global_sample(0, 2, 0)));
  auto col = c.add("w", global_sample(0, 2, 1));
  ASSERT_TRUE(col);
  EXPECT_TRUE(col->steps[1].done);  // masks the return across the episode boundary
  EXPECT_EQ(col->steps[2].episode, 2u);
}

TEST(GlobalColumns, LostDecisionDiscardsThePartialColumn) {
  GlobalColumns c(3);
  c.add("w", global_sample(0, 1, 0));
  c.add("w", global_sample(0, 1, 1));
  EXPECT_FALSE(c.add("w", global_sample(0, 1, 3)));  // 2 lost
  EXPECT_EQ(c.stats().breaks, 1u);
  c.add("w", global_sample(0, 1, 4));
  c.add("w", global_sample(0, 1, 5));
  auto col = c.add("w", global_sample(0, 1, 6));
  ASSERT_TRUE(col);
  EXPECT_EQ(col->steps.front().decision, 3);
}

TEST(GlobalColumns, MinVersionIsTheOldestActingWeights) {
  GlobalColumns c(2);
  c.add("w", global_sample(0, 1, 0, false, 5));
  c.add("w", global_sample(0, 1, 1, false, 3));
  auto col = c.add("w", global_sample(0, 1, 2, false, 6));
  ASSERT_TRUE(col);
  EXPECT_EQ(col->min_version, 3u);
}

}  // namespace
}  // namespace ans::trainer
