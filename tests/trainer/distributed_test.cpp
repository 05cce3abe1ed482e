// Data-parallel trainers (trainer/distributed/): two ranks as two threads of this process, joined over loopback by
// c10d's ProcessGroupGloo, each fed its own share of hand-made samples (rank 1 far fewer, so it often has none for
// an update). After every update both hold the same weights, bit for bit; without the gradient average they part
// at the first update (the check can fail). And the episode share spreads work evenly.
#include <gtest/gtest.h>
#include <unistd.h>

#include <map>
#include <thread>

#include "common/error.h"
#include "tests/trainer/free_port.h"
#include "tests/trainer/samples.h"
#include "trainer/distributed/collective.h"
#include "trainer/distributed/share.h"
#include "trainer/learner.h"

namespace ans::trainer {
namespace {

using test::free_port;

TrainerConfig tiny(std::uint64_t seed) {
  TrainerConfig c;
  c.arch = "tiny";
  c.seed = seed;
  c.memory.capacity = 2000;
  c.memory.max_bytes = 64ull << 20;
  c.slam_batch = 8;
  c.slam_min_samples = 4;
  c.slam_updates = 1, c.slam_per_steps = 2;
  c.local_steps = 2, c.local_batch = 2;
  c.ppo_steps = 2, c.ppo_envs = 2, c.ppo_epochs = 2;
  c.heldout_every = 0;
  return c;
}

struct RankLog {
  std::vector<std::string> kinds;
  std::vector<std::uint64_t> digests;  // after each update
  std::uint64_t initial = 0;
  std::string error;
};

// Rank `rank` of 2: its own streams (rank 0: envs 0 and 1 every turn; rank 1: env 2 every third turn), one agreed
// update per turn, as trainer_run's loop does.
void run_rank(int rank, int port, bool sync, RankLog& log) {
  try {
    Learner learner(tiny(rank == 0 ? 1 : 7));  // other seeds: rank 0's broadcast must make them equal
    DistributedConfig dc;
    dc.world_size = 2, dc.rank = rank, dc.rendezvous = "127.0.0.1:" + std::to_string(port), dc.timeout_s = 60;
    Collective group(dc);
    std::string state = rank == 0 ? learner.shared_state() : std::string();
    group.broadcast(state, 0);
    if (rank == 1) learner.adopt_shared_state(state);
    if (sync) learner.set_gradient_sync(group.gradient_sync());
    log.initial = learner.weights_digest();
    const std::vector<std::uint32_t> envs = rank == 0 ? std::vector<std::uint32_t>{0, 1} : std::vector<std::uint32_t>{2};
    for (int turn = 0; turn < 48; ++turn) {
      if (rank == 0 || turn % 3 == 0) {
        const int step = rank == 0 ? turn : turn / 3;
        for (const std::uint32_t env : envs) {
          ASSERT_FALSE(learner.add_step("w", test::step_sample(env, 1, step)));
          if (step % 2 == 0) ASSERT_FALSE(learner.add_global("w", test::global_sample(env, 1, step / 2)));
        }
      }
      const LearnerDue d = learner.due();
      std::vector<double> v = {d.ppo_columns, d.local_streams, d.local_backlog, d.slam_credit, d.slam_ready};
      group.sum(v);
      const std::string kind = learner.choose({v[0], v[1], v[2], v[3], v[4]}, 2);
      learner.train(kind);
      if (kind.empty()) continue;
      log.kinds.push_back(kind);
      log.digests.push_back(learner.weights_digest());
    }
  } catch (const std::exception& e) {
    log.error = e.what();
  }
}

std::pair<RankLog, RankLog> run_two(bool sync) {
  RankLog a, b;
  const int port = free_port();
  std::thread t0(run_rank, 0, port, sync, std::ref(a)), t1(run_rank, 1, port, sync, std::ref(b));
  t0.join(), t1.join();
  return {a, b};
}

TEST(DataParallel, TwoRanksHoldIdenticalWeightsAfterEveryUpdate) {
  const auto [r0, r1] = run_two(true);
  ASSERT_EQ(r0.error, "");
  ASSERT_EQ(r1.error, "");
  EXPECT_EQ(r0.initial, r1.initial);  // rank 1 (another seed) took rank 0's networks
  ASSERT_EQ(r0.kinds, r1.kinds);      // the same updates, in the same order
  std::map<std::string, int> count;
  for (const auto& k : r0.kinds) ++count[k];
  EXPECT_GE(count["slam"], 3);
  EXPECT_GE(count["local"], 3);
  EXPECT_GE(count["ppo"], 2);
  ASSERT_EQ(r0.digests.size(), r1.digests.size());
  for (std::size_t i = 0; i < r0.digests.size(); ++i)
    EXPECT_EQ(r0.digests[i], r1.digests[i]) << "after update " << i << " (" << r0.kinds[i] << ")";
  EXPECT_NE(r0.digests.back(), r0.initial);  // and they trained
}

// The control: the same two ranks without the gradient average part at their first update.
TEST(DataParallel, WithoutTheGradientAverageTheRanksDiverge) {
  const auto [r0, r1] = run_two(false);
  ASSERT_EQ(r0.error, "");
  ASSERT_EQ(r1.error, "");
  EXPECT_EQ(r0.initial, r1.initial);
  ASSERT_FALSE(r0.digests.empty());
  EXPECT_NE(r0.digests.front(), r1.digests.front());
}

TEST(DataParallel, EpisodesAreSharedEvenlyAndTheSameWayOnEveryRank) {
  for (const int world : {2, 3, 4}) {
    std::vector<int> n(static_cast<std::size_t>(world), 0);
    // Two workers x 4 envs x 500 episodes: the few-workers case, where hashing workers alone would be lumpy.
    for (const char* worker : {"0f.12.aa.01", "0f.12.aa.02"})
      for (std::uint32_t env = 0; env < 4; ++env)
        for (std::uint64_t ep = 1; ep <= 500; ++ep) {
          const int r = rank_of_episode(worker, env, ep, world);
          ASSERT_EQ(r, rank_of_episode(worker, env, ep, world));
          ASSERT_GE(r, 0);
          ASSERT_LT(r, world);
          ++n[static_cast<std::size_t>(r)];
        }
    for (const int k : n) EXPECT_NEAR(k, 4000.0 / world, 0.06 * 4000.0 / world) << "world " << world;
  }
  EXPECT_EQ(rank_of_episode("w", 0, 1, 1), 0);
}

TEST(DataParallel, BadOptionsAreNamed) {
  DistributedConfig c;
  c.world_size = 2, c.rank = 2;
  EXPECT_THROW(c.validate(), Error);
  c.rank = 1, c.rendezvous = "hostonly";
  try {
    c.validate();
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("--rendezvous 'hostonly'"), std::string::npos);
  }
  c.rendezvous = "h:70000";
  EXPECT_THROW(c.validate(), Error);
  c.rendezvous = "h:29500";
  EXPECT_NO_THROW(c.validate());
}

}  // namespace
}  // namespace ans::trainer
