// The SLAM update learns rendered structure, imitation learns a goal-following rule, checkpoints resume exactly.
#include <ATen/Parallel.h>
#include <torch/torch.h>

#include <filesystem>

#include "agent/networks/modules.h"
#include "agent/networks/precision.h"
#include "tests/trainer/precision_param.h"
#include "common/error.h"
#include "trainer/checkpoint.h"
#include "trainer/imitation.h"
#include "trainer/runtime.h"
#include "trainer/slam_update.h"

namespace ans::trainer {
namespace {

const networks::Arch kArch = networks::Arch::tiny();

// A synthetic corridor: a wall `d` cells ahead. The frame shows the floor below a horizon line whose height grows
// with d (as a camera sees a farther wall), so the egocentric map is a function of the image.
void push_corridor(SlamMemory& m, int d, double turn) {
  const int S = kArch.frame_size, V = kArch.vision_range;
  std::vector<uint8_t> rgb(static_cast<size_t>(S) * S * 3);
  const int horizon = S / 2 + (V - d) * (S / 2) / V;
  for (int r = 0; r < S; ++r) {
    for (int c = 0; c < S; ++c) {
      const bool floor = r >= horizon;
      for (int k = 0; k < 3; ++k) rgb[(static_cast<size_t>(r) * S + c) * 3 + k] = floor ? 200 - 40 * k : 40 + 30 * k;
    }
  }
  std::vector<float> gt(2 * static_cast<size_t>(V) * V, 0.0f);
  for (int i = V - d; i < V; ++i) {
    for (int j = 0; j < V; ++j) gt[static_cast<size_t>(V) * V + i * V + j] = 1.0f;  // explored up to the wall
  }
  for (int j = 0; j < V; ++j) gt[static_cast<size_t>(V - d) * V + j] = 1.0f;  // the wall row
  m.push({rgb, rgb, gt, {}, {0.25, 0.0, turn}, {0.24, 0.01, turn + 0.02}});
}

SlamMemory corridor_memory() {
  SlamMemoryConfig c;
  c.frame_size = kArch.frame_size;
  c.vision_range = kArch.vision_range;
  c.codec = FrameCodec::Raw;
  c.capacity = 64;
  c.max_bytes = 64 * SlamMemory::raw_sample_bytes(c.frame_size, c.vision_range);
  SlamMemory m(c);
  for (int k = 0; k < 64; ++k) push_corridor(m, 4 + (k * 7) % (kArch.vision_range - 6), 0.1 * (k % 3 - 1));
  return m;
}

INSTANTIATE_TEST_SUITE_P(Precision, BothPrecisions,
                         ::testing::Values(networks::Precision::fp32, networks::Precision::bf16), precision_test_name);

TEST_P(BothPrecisions, SlamLossFallsOnRenderedStructure) {
  torch::manual_seed(21);
  SlamMemory memory = corridor_memory();
  SlamUpdateConfig cfg;
  cfg.lr = 1e-3;
  cfg.batch = 16;
  SlamTrainer trainer(networks::NeuralSlam(kArch), cfg);
  Rng rng = make_rng(5);
  SlamBatch eval;
  std::vector<size_t> all(memory.size());
  for (size_t i = 0; i < all.size(); ++i) all[i] = i;
  memory.gather(all, eval);
  MapScores exp_before, exp_after;
  const SlamLosses before = trainer.evaluate(eval, nullptr, &exp_before);
  SlamBatch b;
  for (int step = 0; step < 40; ++step) {
    memory.sample(cfg.batch, rng, b);
    trainer.update(b);
  }
  const SlamLosses after = trainer.evaluate(eval, nullptr, &exp_after);
  // Measured: explored 0.70 -> 0.47, obstacle 0.78 -> 0.28, pose 1.6e-3 -> ~0, explored IoU 0 -> 0.60.
  EXPECT_LT(after.explored, 0.8 * before.explored);
  EXPECT_LT(after.obstacle, 0.6 * before.obstacle);
  EXPECT_LT(after.pose, 0.5 * before.pose);
  EXPECT_LT(after.total, 0.5 * before.total);
  EXPECT_GT(exp_after.iou(), exp_before.iou());
  EXPECT_GT(exp_after.iou(), 0.5);
}

TEST(Checkpoint, ResumingGivesIdenticalTraining) {
  const auto path = (std::filesystem::temp_directory_path() / "ans_trainer_test.ckpt").string();
  SlamMemory memory = corridor_memory();
  SlamUpdateConfig cfg;
  cfg.batch = 8;
  auto run = [&](SlamTrainer& t, Rng& rng, int steps) {
    std::vector<double> losses;
    SlamBatch b;
    for (int s = 0; s < steps; ++s) {
      memory.sample(cfg.batch, rng, b);
      losses.push_back(t.update(b).total);  // dropout draws from torch's generator
    }
    return losses;
  };
  torch::manual_seed(1);
  networks::NeuralSlam net_a(kArch);
  SlamTrainer a(net_a, cfg);
  Rng rng_a = make_rng(2);
  run(a, rng_a, 3);
  CheckpointParts parts{{{"slam", net_a.ptr().get()}}, {{"slam", &a.optimizer()}}, {{"slam_updates", 3}}, &rng_a};
  save_checkpoint(path, parts);
  const auto continued = run(a, rng_a, 3);

  torch::manual_seed(99);  // different initial weights and generator: the checkpoint must overwrite both
  networks::NeuralSlam net_b(kArch);
  SlamTrainer b(net_b, cfg);
  Rng rng_b = make_rng(77);
  CheckpointParts load{{{"slam", net_b.ptr().get()}}, {{"slam", &b.optimizer()}}, {}, &rng_b};
  load_checkpoint(path, load);
  EXPECT_EQ(load.counters.at("slam_updates"), 3);
  const auto resumed = run(b, rng_b, 3);
  EXPECT_EQ(continued, resumed);
  net_a->eval();
  net_b->eval();
  const auto x = torch::rand({2, 3, kArch.frame_size, kArch.frame_size});
  EXPECT_TRUE(torch::equal(net_a->forward(x, x, torch::zeros({2, 3})).ego, net_b->forward(x, x, torch::zeros({2, 3})).ego));

  CheckpointParts missing{{{"global", net_b.ptr().get()}}, {}, {}, nullptr};
  EXPECT_THROW(load_checkpoint(path, missing), Error);
  EXPECT_THROW(load_checkpoint(path + ".nope", load), Error);
  std::filesystem::remove(path);
}

// Expert: forward when the goal is within 15 deg ahead, else turn toward it (the deterministic local policy).
TEST_P(BothPrecisions, ImitationLearnsToTurnTowardTheGoal) {
  torch::manual_seed(8);
  networks::LocalPolicyNet net(kArch);
  ImitationConfig cfg;
  cfg.lr = 1e-2;
  ImitationTrainer trainer(net, cfg);
  const int T = cfg.update_every, N = 16, S = kArch.frame_size;
  auto h = torch::zeros({N, kArch.local.hidden});
  double first_loss = 0, last_loss = 0, last_accuracy = 0;  // means over the first and last 5 updates
  for (int iter = 0; iter < 50; ++iter) {
    ImitationSequence s;
    s.rgb = torch::full({T, N, 3, S, S}, 0.5f);  // uninformative frames: the goal embeddings must carry it
    const auto angle = torch::randint(0, 72, {T, N}, torch::kLong);
    s.bins = torch::stack({angle, torch::randint(0, 24, {T, N}, torch::kLong), torch::randint(0, 25, {T, N}, torch::kLong)}, 2);
    s.masks = torch::ones({T, N});
    // Bins 0..2 and 69..71 are within 15 deg; 3..35 the goal is to the left (counter-clockwise).
    s.targets = torch::where((angle < 3) | (angle >= 69), torch::zeros_like(angle),
                             torch::where(angle < 36, torch::ones_like(angle), torch::full_like(angle, 2)));
    const ImitationResult r = trainer.update(s, h);
    h = r.hidden;
    if (iter < 5) first_loss += r.loss / 5;
    if (iter >= 45) last_loss += r.loss / 5, last_accuracy += r.accuracy / 5;
  }
  // Measured: loss 1.02 -> 0.53 (chance is ln 3 = 1.10), accuracy ~0.81.
  EXPECT_LT(last_loss, 0.7 * first_loss);
  EXPECT_GT(last_accuracy, 0.7);
}

TEST(Runtime, SetsTheThreadCount) {
  const networks::PrecisionOverride keep(networks::precision());  // init_runtime sets the process precision
  const RuntimeInfo info = init_runtime({2, true});
  EXPECT_EQ(info.threads, 2);
  EXPECT_EQ(info.precision, networks::resolve_precision("auto", info.cuda));
  EXPECT_EQ(networks::precision(), info.precision);
  EXPECT_EQ(at::get_num_threads(), 2);
  EXPECT_THROW(init_runtime({-1, true}), Error);
  EXPECT_THROW(init_runtime({2, true, "half"}), Error);
}

}  // namespace
}  // namespace ans::trainer
