// The SLAM supervision end to end, as the demo moves it: the simulator's ground-truth projection, bit-packed by
// the server's codec, a StepSample on the trainer wire and back, the learner's pairing into its SLAM memory, and the
// batch the SLAM update sees. Checks that the obstacle channel survives unchanged, lies where the scene puts it in
// the patch layout (row 0 farthest, the agent at the bottom centre, left on the left), agrees with the frame, and
// that the pose target and the agent's use of the correction are the same convention.
#include <gtest/gtest.h>

#include <cmath>

#include "agent/learned/inputs.h"
#include "agent/worker/trainer_wire.h"
#include "server/service/observation_codec.h"
#include "server/sim/simulator.h"
#include "tests/server/sim/test_scenes.h"
#include "trainer/learner.h"
#include "trainer/slam_update.h"

namespace ans::trainer {
namespace {

// A 4 x 4 m room, a red box 1.0-1.4 m ahead of the start and 0.3-0.9 m to its left (start (1, 2), facing +x).
std::shared_ptr<const sim::SceneModel> box_ahead_left() {
  scene::Mesh m = sim::testing::box_room(4.0f, 4.0f);
  const int red = sim::testing::add_material(m, "red_box", {0.9f, 0.1f, 0.1f});
  sim::testing::add_box(m, {2.0f, 2.3f, 0.0f}, {2.4f, 2.9f, 1.0f}, red);
  return sim::SceneModel::build(m, {});
}

TEST(SlamPipeline, ObstacleChannelArrivesIntactAlignedWithTheFrame) {
  sim::SimConfig sc;  // the server's defaults: 128 x 128 frames, 2 x 64 x 64 patch of 5 cm cells (arch small)
  sc.render_threads = 1;
  sc.max_steps = 1000;
  sim::Simulator sim(sc, motion::MotionModel::builtin("locobot"), 1);
  sim::EpisodeSpec e;
  e.scene = box_ahead_left();
  e.T_world_start = {1.0, 2.0, 0.0};
  e.id = "pipeline";
  sim.reset(0, e);

  TrainerConfig tc;
  tc.arch = "small";
  tc.memory.capacity = 16;
  tc.memory.max_bytes = 16ull << 20;
  tc.memory.codec = FrameCodec::Raw;  // the pixels are compared below; JPEG would only blur them
  tc.heldout_every = 0;
  Learner learner(tc);
  const int V = 64, S = 128;
  ASSERT_EQ(sc.projection.vision_range, V);

  // Two steps: the start view and one after a 10-degree turn (a pair needs two consecutive samples).
  std::vector<std::vector<float>> truth;
  std::vector<Pose2> odometry, true_change;
  for (int k = 0; k < 2; ++k) {
    if (k > 0) {
      const motion::Action a[1] = {motion::Action::TurnLeft};
      sim.step(a);
    }
    const auto gt = sim.gt_projection(0);
    truth.emplace_back(gt.begin(), gt.end());
    learned::StepSample s;
    s.env = 0, s.episode = 3, s.step = k;
    const auto rgb = sim.frames().rgb(0);
    s.rgb.assign(rgb.begin(), rgb.end());
    s.has_supervision = true;
    s.proj_bits.assign(2 * V * V / 8, 0);
    service::codec::pack_bits(gt, s.proj_bits);  // as the server's sim_host
    s.odometry = sim.result(0).odometry;
    s.true_change = sim.result(0).true_delta;
    odometry.push_back(s.odometry);
    true_change.push_back(s.true_change);
    msg::StepSampleMsg m;  // the worker -> trainer wire
    worker::wire::to_msg(s, m);
    learned::StepSample back;
    ASSERT_FALSE(worker::wire::from_msg(m, back).has_value());
    ASSERT_FALSE(learner.add_step("worker-a", std::move(back)).has_value());
  }
  ASSERT_EQ(learner.memory().size(), 1u);
  SlamBatch b;
  const std::size_t idx[1] = {0};
  learner.memory().gather(idx, b);
  ASSERT_EQ(b.gt_ego.size(), static_cast<std::size_t>(2 * V * V));

  // 1. Bit-exact: what the SLAM update reads is the simulator's projection of the pair's current (second) frame.
  EXPECT_EQ(b.gt_ego, truth[1]);
  // Its frames are the pair's, in order, and the odometry / true change are the current step's.
  const auto rgb_now = sim.frames().rgb(0);
  EXPECT_TRUE(std::equal(b.rgb_curr.begin(), b.rgb_curr.end(), rgb_now.begin()));
  EXPECT_NEAR(b.odometry[2], odometry[1].theta, 1e-6);
  EXPECT_NEAR(b.true_change[2], true_change[1].theta, 1e-6);

  // 2. The first view (heading exactly +x): obstacle cells where the box is, not mirrored left/right or up/down.
  const std::vector<float>& g = truth[0];
  auto count = [&](int ch, int i0, int i1, int j0, int j1) {
    int n = 0;
    for (int i = i0; i < i1; ++i)
      for (int j = j0; j < j1; ++j) n += g[static_cast<std::size_t>(ch * V * V + i * V + j)] > 0.5f;
    return n;
  };
  // Box: forward 1.0-1.4 m = rows 36-43, right -0.9..-0.3 m = columns 14-25 (+1 cell of margin each side).
  const int box = count(0, 35, 45, 13, 27);
  const int mirrored_lr = count(0, 35, 45, V - 27, V - 13);
  const int mirrored_ud = count(0, V - 45, V - 35, 13, 27);
  const int obstacles = count(0, 0, V, 0, V), explored = count(1, 0, V, 0, V);
  std::printf("[pipeline] obstacle cells %d of %d (%.1f%%), explored %d (%.1f%%); box region %d, mirrored l/r %d, u/d %d\n",
              obstacles, V * V, 100.0 * obstacles / (V * V), explored, 100.0 * explored / (V * V), box, mirrored_lr,
              mirrored_ud);
  EXPECT_GE(box, 15);  // the box's near face (a row of ~12 cells) and its right face
  EXPECT_EQ(mirrored_lr, 0);
  EXPECT_EQ(mirrored_ud, 0);
  // The far wall (3.0 m ahead = rows 0-4) is an obstacle where the box does not hide it.
  EXPECT_GT(count(0, 0, 6, 0, V), 20);
  EXPECT_GT(obstacles, V * V / 100);  // a few percent of the patch, never empty
  EXPECT_LT(obstacles, V * V / 5);
  // The explored channel covers the obstacle cells (a point is seen there) and the floor in the 90-degree cone.
  EXPECT_GT(explored, obstacles);

  // 3. The frame agrees: the red box is in the left half of the image (column < S / 2), none in the right half.
  int red_left = 0, red_right = 0;
  const std::vector<std::uint8_t>& f = b.rgb_prev;  // the first view
  for (int r = 0; r < S; ++r)
    for (int c = 0; c < S; ++c) {
      const std::uint8_t* p = &f[static_cast<std::size_t>((r * S + c) * 3)];
      if (p[0] > 120 && p[0] > 3 * p[1] && p[0] > 3 * p[2]) ++(c < S / 2 ? red_left : red_right);
    }
  EXPECT_GT(red_left, 200);
  EXPECT_EQ(red_right, 0);
}

// The pose estimator's target (trainer: true change - odometry, angle wrapped) composed the way the agent applies a
// correction (agent/learned: corrected_pose_change) gives back the true change: a sign or frame mismatch between
// the two sides fails here. Includes a turn across +-pi (the wrap) and a sideways slip.
TEST(SlamPipeline, PoseTargetAppliedAsTheAgentDoesGivesTheTrueChange) {
  const networks::Arch arch = networks::Arch::by_name("tiny");
  const int S = arch.frame_size, V = arch.vision_range;
  const std::vector<std::pair<Pose2, Pose2>> cases = {
      {{0.25, 0.0, 0.0}, {0.231, -0.012, 0.031}},           // forward, drifted right, turned left
      {{0.0, 0.0, 0.1745}, {0.004, 0.003, 0.1511}},          // left turn, under-turned
      {{0.0, 0.0, -0.1745}, {-0.002, 0.01, -0.2012}},        // right turn, over-turned
      {{0.0, 0.0, 3.13}, {0.0, 0.0, -3.12}},                 // across +-pi: the error is +0.033, not -6.25
  };
  SlamBatch b;
  b.size = static_cast<int>(cases.size());
  const std::size_t n = cases.size();
  b.rgb_prev.assign(n * S * S * 3, 0);
  b.rgb_curr.assign(n * S * S * 3, 0);
  b.gt_ego.assign(n * 2 * V * V, 0.0f);
  for (const auto& [odo, truth] : cases) {
    b.odometry.insert(b.odometry.end(), {float(odo.x), float(odo.y), float(odo.theta)});
    b.true_change.insert(b.true_change.end(), {float(truth.x), float(truth.y), float(truth.theta)});
  }
  const SlamTensors t = to_tensors(b, S, V, torch::kCPU);
  const torch::Tensor err = t.pose_error.contiguous();
  for (std::size_t k = 0; k < n; ++k) {
    const float* c = err.data_ptr<float>() + 3 * k;
    const Pose2 change = learned::corrected_pose_change(cases[k].first, c[0], c[1], c[2]);
    const Pose2& truth = cases[k].second;
    EXPECT_NEAR(change.x, truth.x, 1e-6) << k;
    EXPECT_NEAR(change.y, truth.y, 1e-6) << k;
    EXPECT_NEAR(std::abs(wrap_angle(change.theta - truth.theta)), 0.0, 1e-6) << k;
    EXPECT_LT(std::abs(c[2]), 0.1f) << k;  // the wrapped error is small even across +-pi
  }
  // And composed onto a pose: T * change = T * truth (the map-frame pose the agent ends up with).
  const Pose2 T{1.0, -2.0, 2.5};
  const float* c = err.data_ptr<float>();
  const Pose2 a = T * learned::corrected_pose_change(cases[0].first, c[0], c[1], c[2]), e = T * cases[0].second;
  EXPECT_NEAR(a.x, e.x, 1e-6);
  EXPECT_NEAR(a.y, e.y, 1e-6);
}

}  // namespace
}  // namespace ans::trainer
