// Trainer traffic over DDS (domains 155-157): weights from a publisher process to TrainerLink receivers (blob
// identical, versions increase, a late joiner gets the latest), and samples from a TrainerLink to the trainer's
// intake, paired into SLAM samples.
#include <gtest/gtest.h>
#include <signal.h>

#include <algorithm>
#include <chrono>
#include <tuple>
#include <condition_variable>
#include <mutex>
#include <thread>

#include "agent/worker/trainer_link.h"
#include "dds/participant.h"
#include "tests/dds/child_process.h"
#include "tests/trainer/blob.h"
#include "tests/trainer/samples.h"
#include "trainer/service/intake.h"
#include "trainer/streams.h"

namespace ans {
namespace {

struct Received {
  std::mutex m;
  std::condition_variable cv;
  std::vector<std::pair<std::uint64_t, std::string>> blobs;
  bool wait_for_version(std::uint64_t v, std::chrono::seconds t) {
    std::unique_lock lock(m);
    return cv.wait_for(lock, t, [&] { return !blobs.empty() && blobs.back().first >= v; });
  }
};

dds::DdsConfig domain(int d) {
  dds::DdsConfig c;
  c.domain_id = d;
  return c;
}

TEST(TrainerDds, WeightsReachWorkersAndALateJoinerGetsTheLatest) {
  test::ChildProcess trainer({ANS_TRAINER_PEER, "155", "3"});
  // An early worker: joined before the broadcast.
  worker::TrainerLink early(domain(155));
  Received got;
  early.on_weights([&](const std::string& model, std::uint64_t v, std::string bytes) {
    EXPECT_EQ(model, "slam");
    std::lock_guard lock(got.m);
    got.blobs.emplace_back(v, std::move(bytes));
    got.cv.notify_all();
  });
  ASSERT_EQ(trainer.line(), "published 3");
  ASSERT_TRUE(got.wait_for_version(3, std::chrono::seconds(10)));
  {
    std::lock_guard lock(got.m);
    for (std::size_t i = 1; i < got.blobs.size(); ++i) EXPECT_GT(got.blobs[i].first, got.blobs[i - 1].first);
    EXPECT_EQ(got.blobs.back().second, test::blob_for(3));
  }
  // A late joiner, whose callback is set only after a while: transient-local history, latest version only.
  worker::TrainerLink late(domain(155));
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  Received late_got;
  late.on_weights([&](const std::string&, std::uint64_t v, std::string bytes) {
    std::lock_guard lock(late_got.m);
    late_got.blobs.emplace_back(v, std::move(bytes));
    late_got.cv.notify_all();
  });
  ASSERT_TRUE(late_got.wait_for_version(3, std::chrono::seconds(10)));
  std::lock_guard lock(late_got.m);
  EXPECT_EQ(late_got.blobs.back().second, test::blob_for(3));
  EXPECT_EQ(late.stats().weights_received, late_got.blobs.size());
  EXPECT_EQ(trainer.stop(SIGTERM), 0);
}

TEST(TrainerDds, SamplesTravelToTheTrainerAndArePaired) {
  dds::DdsConfig tc = domain(156);
  tc.transport.shm = false;
  tc.transport.data_sharing = false;
  dds::Participant trainer_participant(tc);
  trainer::SampleIntake intake(trainer_participant, {});
  worker::TrainerLink link(domain(156));
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (!link.trainer_present() && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  ASSERT_TRUE(link.trainer_present());

  // Two envs, 6 steps each; round 3 of env 1 is lost on the worker side (not sent).
  for (int k = 0; k < 6; ++k) {
    std::vector<learned::StepSample> round{test::step_sample(0, 1, k)};
    if (k != 3) round.push_back(test::step_sample(1, 2, k));
    ASSERT_TRUE(link.publish_steps(round));
  }
  learned::EpisodeSummary e;
  e.episode = 1, e.steps = 6, e.covered_m2 = 3.5;
  ASSERT_TRUE(link.publish_episode(e));
  ASSERT_TRUE(link.publish_globals(std::vector<learned::GlobalSample>{test::global_sample(0, 1, 0)}));

  std::vector<trainer::FromWorker<learned::StepSample>> steps;
  std::vector<trainer::FromWorker<learned::GlobalSample>> globals;
  std::vector<trainer::FromWorker<learned::EpisodeSummary>> episodes;
  while ((steps.size() < 11 || globals.empty() || episodes.empty()) && std::chrono::steady_clock::now() < deadline) {
    intake.wait(std::chrono::milliseconds(50));
    intake.drain(steps, globals, episodes);
  }
  ASSERT_EQ(steps.size(), 11u);
  ASSERT_EQ(globals.size(), 1u);
  ASSERT_EQ(episodes.size(), 1u);
  EXPECT_DOUBLE_EQ(episodes[0].sample.covered_m2, 3.5);
  EXPECT_EQ(steps[0].worker, link.id());  // the sender is named by its participant, not by a claim
  EXPECT_EQ(intake.stats().lost_messages, 0u);

  trainer::StepStreams streams(5, 64);
  std::vector<std::tuple<std::uint32_t, int, int>> pairs;
  for (auto& s : steps) {
    streams.add(s.worker, std::move(s.sample), [&](const learned::StepSample& a, const learned::StepSample& b) {
      EXPECT_EQ(a.rgb, test::step_sample(a.env, a.episode, a.step).rgb);
      pairs.emplace_back(b.env, a.step, b.step);
    });
  }
  std::sort(pairs.begin(), pairs.end());
  const std::vector<std::tuple<std::uint32_t, int, int>> want{{0, 0, 1}, {0, 1, 2}, {0, 2, 3}, {0, 3, 4}, {0, 4, 5},
                                                              {1, 0, 1}, {1, 1, 2}, {1, 4, 5}};
  EXPECT_EQ(pairs, want);
  EXPECT_EQ(link.stats().steps_sent, 11u);
}

TEST(TrainerDds, MalformedSamplesAreRejectedWithAReason) {
  dds::DdsConfig tc = domain(157);
  tc.transport.shm = false;
  tc.transport.data_sharing = false;
  dds::Participant trainer_participant(tc);
  trainer::SampleIntake intake(trainer_participant, {});
  worker::TrainerLink link(domain(157));
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (!link.trainer_present() && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  auto bad = test::step_sample(0, 1, 0);
  bad.expert_action = 5;
  ASSERT_TRUE(link.publish_steps(std::vector<learned::StepSample>{bad, test::step_sample(0, 1, 1)}));
  std::vector<trainer::FromWorker<learned::StepSample>> steps;
  std::vector<trainer::FromWorker<learned::GlobalSample>> globals;
  std::vector<trainer::FromWorker<learned::EpisodeSummary>> episodes;
  while (steps.empty() && std::chrono::steady_clock::now() < deadline) {
    intake.wait(std::chrono::milliseconds(50));
    intake.drain(steps, globals, episodes);
  }
  ASSERT_EQ(steps.size(), 1u);  // the good one of the message
  const trainer::IntakeStats st = intake.stats();
  EXPECT_EQ(st.rejected, 1u);
  EXPECT_NE(st.last_reject.find("expert action 5"), std::string::npos) << st.last_reject;
}

}  // namespace
}  // namespace ans
