// The trainer's learner (tiny arch) and its process loop: arch checks, PPO staleness, exact resume, and a run fed
// over DDS with frames rendered by the real simulator whose SLAM loss falls (domain 158).
#include "trainer/learner.h"

#include <gtest/gtest.h>

#include <atomic>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <thread>

#include "agent/networks/modules.h"
#include "agent/worker/trainer_link.h"
#include "common/error.h"
#include "server/sim/simulator.h"
#include "tests/server/sim/test_scenes.h"
#include "tests/trainer/samples.h"
#include "trainer/service/trainer_run.h"

namespace ans::trainer {
namespace {

TrainerConfig tiny() {
  TrainerConfig c;
  c.arch = "tiny";
  c.memory.capacity = 2000;
  c.memory.max_bytes = 64ull << 20;
  c.slam_batch = 8;
  c.slam_min_samples = 4;
  c.heldout_every = 0;
  return c;
}

TEST(Learner, RejectsSamplesOfAnotherArch) {
  Learner l(tiny());
  EXPECT_NE(l.add_step("w", test::step_sample(0, 1, 0, 128, 64)).value_or("").find("--arch tiny"), std::string::npos);
  EXPECT_NE(l.add_global("w", test::global_sample(0, 1, 0, false, 0, 240)).value_or("").find("G = 240"),
            std::string::npos);
  EXPECT_FALSE(l.add_step("w", test::step_sample(0, 1, 0)));
  EXPECT_EQ(l.counters().rejected, 2u);
}

// Staleness counts changes of the global policy (PPO updates reaching a broadcast), not versions: SLAM and local
// updates bump the shared version every broadcast, and a 1000-step episode spans many broadcasts.
TEST(Learner, DropsPpoColumnsActedBeforeTooManyGlobalPolicyChanges) {
  TrainerConfig c = tiny();
  c.ppo_steps = 2, c.ppo_envs = 2, c.max_staleness = 1;
  Learner l(c);
  auto add_columns = [&](std::uint32_t first_env, std::uint64_t version) {
    for (std::uint32_t env = first_env; env < first_env + 2; ++env)
      for (int d = 0; d < 3; ++d) l.add_global("w", test::global_sample(env, 1, d, false, version));
  };
  for (int k = 0; k < 3; ++k) l.next_weights();  // v3; the global policy never changed
  add_columns(0, 1);
  EXPECT_EQ(l.counters().columns_stale, 0u);     // acted by v1: same global policy as v3
  ASSERT_EQ(l.train_once(), "ppo");
  l.next_weights();  // v4: the first global change
  add_columns(2, 3);  // one change after v3: within max_staleness = 1
  EXPECT_EQ(l.counters().columns_stale, 0u);
  ASSERT_EQ(l.train_once(), "ppo");
  l.next_weights();  // v5: the second change
  l.next_weights();  // v6: no change
  add_columns(4, 3);  // two changes after v3: stale
  EXPECT_EQ(l.counters().columns_stale, 2u);
  EXPECT_NE(l.train_once(), "ppo");
  add_columns(6, 4);  // one change after v4
  EXPECT_EQ(l.train_once(), "ppo");
  EXPECT_EQ(l.counters().ppo_updates, 3u);
  EXPECT_EQ(l.counters().columns_stale, 2u);
}

TEST(Learner, ResumeContinuesExactly) {
  TrainerConfig c = tiny();
  c.slam_updates = 100, c.slam_per_steps = 1, c.max_credit = 1000;
  const auto dir = std::filesystem::temp_directory_path() / ("ans-learner-resume-" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::vector<double> after_a, after_b;
  {
    Learner a(c);
    for (int k = 0; k < 20; ++k) ASSERT_FALSE(a.add_step("w", test::step_sample(0, 1, k)));
    // 20 steps = 4 sequences of 5 of one stream (a backlog) and SLAM credit: both due, so they alternate.
    for (int k = 0; k < 3; ++k) {
      ASSERT_EQ(a.train_once(), "local");
      ASSERT_EQ(a.train_once(), "slam");
    }
    a.take_metrics();  // the losses before the checkpoint are not part of the comparison
    a.save(dir);
    for (int k = 0; k < 4; ++k) {
      a.train_once();
      after_a.push_back(a.take_metrics()[0].second);
    }
  }
  Learner b(c);
  b.load(dir);
  EXPECT_EQ(b.counters().slam_updates, 3u);
  EXPECT_EQ(b.memory().size(), 19u);
  for (int k = 0; k < 4; ++k) {
    b.train_once();
    after_b.push_back(b.take_metrics()[0].second);
  }
  EXPECT_EQ(after_a, after_b);
  std::filesystem::remove_all(dir);
}

// A new run from a finished run's (or shipped) weights: the networks hold them, and the fresh optimisers train
// those very parameters (a load that swapped tensors would leave the optimisers updating orphans).
TEST(Learner, InitWeightsStartsFromExportedNetworksAndTrainsThem) {
  TrainerConfig c = tiny();
  c.slam_updates = 100, c.slam_per_steps = 1, c.max_credit = 1000;
  const auto dir = std::filesystem::temp_directory_path() / ("ans-learner-init-" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  Learner a(c);
  for (int k = 0; k < 10; ++k) ASSERT_FALSE(a.add_step("w", test::step_sample(0, 1, k)));
  for (int k = 0; k < 3; ++k) ASSERT_FALSE(a.train_once().empty());
  a.export_weights(dir);
  const auto trained = a.next_weights();

  c.seed = 2;  // other initial networks
  Learner b(c);
  EXPECT_NE(b.next_weights()[0].second, trained[0].second);
  b.init_weights(dir);
  const auto loaded = b.next_weights();
  ASSERT_EQ(loaded.size(), trained.size());
  for (std::size_t i = 0; i < loaded.size(); ++i) EXPECT_EQ(loaded[i].second, trained[i].second) << loaded[i].first;
  for (int k = 0; k < 10; ++k) ASSERT_FALSE(b.add_step("w", test::step_sample(0, 1, k)));
  ASSERT_EQ(b.train_once(), "local");
  ASSERT_EQ(b.train_once(), "slam");
  const auto after = b.next_weights();
  EXPECT_NE(after[0].second, loaded[0].second) << "the SLAM update did not change the loaded network";
  EXPECT_NE(after[2].second, loaded[2].second) << "the imitation update did not change the loaded network";
  EXPECT_THROW(b.init_weights(dir), Error);  // only before any update

  Learner missing(c);
  std::filesystem::remove(dir / "local.pt");
  try {
    missing.init_weights(dir);
    ADD_FAILURE() << "no error for a folder without local.pt";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("local.pt"), std::string::npos) << e.what();
  }
  std::filesystem::remove_all(dir);
}

// Frames rendered by the simulator in a small room with boxes, random walk; one sample per step.
std::vector<learned::StepSample> sim_samples(int steps) {
  scene::Mesh m = sim::testing::box_room(4.0f, 4.0f);
  const int box = sim::testing::add_material(m, "box", {0.8f, 0.2f, 0.2f});
  sim::testing::add_box(m, {1.0f, 1.0f, 0.0f}, {1.5f, 1.6f, 1.0f}, box);
  sim::testing::add_box(m, {2.6f, 2.2f, 0.0f}, {3.0f, 3.2f, 0.8f}, box);
  auto scene = sim::SceneModel::build(m, {});
  sim::SimConfig sc;
  sc.camera.width = sc.camera.height = 64;
  sc.projection.width = sc.projection.height = 64;
  sc.projection.vision_range = 32;
  sc.projection.cell_m = 0.1;
  sc.render_threads = 1;
  sc.max_steps = 100000;
  sim::Simulator sim(sc, motion::MotionModel::builtin("locobot"), 1);
  sim::EpisodeSpec e;
  e.scene = scene;
  e.T_world_start = {0.5, 0.5, 0.3};
  e.id = "trainer-test";
  sim.reset(0, e);
  Rng rng = make_rng(4);
  std::vector<learned::StepSample> out;
  for (int k = 0; k < steps; ++k) {
    learned::StepSample s;
    s.env = 0, s.episode = 1, s.step = k;
    const auto rgb = sim.frames().rgb(0);
    s.rgb.assign(rgb.begin(), rgb.end());
    s.odometry = sim.result(0).odometry;
    s.true_change = sim.result(0).true_delta;
    s.has_supervision = true;
    const auto gt = sim.gt_projection(0);
    s.proj_bits.assign(gt.size() / 8, 0);
    for (std::size_t i = 0; i < gt.size(); ++i)
      if (gt[i] > 0.5f) s.proj_bits[i >> 3] |= static_cast<std::uint8_t>(1u << (i & 7));
    out.push_back(std::move(s));
    const motion::Action a = std::uniform_int_distribution<int>(0, 3)(rng) == 0 ? motion::Action::TurnLeft
                                                                                 : motion::Action::Forward;
    const motion::Action acts[1] = {sim.result(0).collided ? motion::Action::TurnRight : a};
    sim.step(acts);
  }
  return out;
}

// Held-out metrics say how sparse the obstacle target is and whether the estimator beats raw odometry; the
// exported weights carry that verdict (slam_pose.json) for agents that load the folder.
TEST(Learner, HeldOutMetricsAndThePoseVerdictTravelWithTheWeights) {
  TrainerConfig c = tiny();
  c.heldout_every = 2;
  Learner l(c);
  for (auto& s : sim_samples(40)) ASSERT_FALSE(l.add_step("w", std::move(s)).has_value());
  std::map<std::string, double> m;
  for (const auto& [k, v] : l.take_metrics()) m[k] = v;
  ASSERT_TRUE(m.count("obstacle_truth_share") && m.count("heldout_pose_loss_odometry"));
  EXPECT_GT(m["obstacle_truth_share"], 0.0);  // the room's walls and boxes
  EXPECT_LT(m["obstacle_truth_share"], 0.5);
  EXPECT_GT(m["explored_truth_share"], m["obstacle_truth_share"]);
  EXPECT_GT(m["heldout_pose_loss_odometry"], 0.0);  // locobot odometry noise
  const auto dir = std::filesystem::temp_directory_path() / ("ans-learner-verdict-" + std::to_string(::getpid()));
  l.export_weights(dir);
  auto j = nlohmann::json::parse(std::ifstream(dir / "slam_pose.json"));
  EXPECT_DOUBLE_EQ(j["heldout_odometry_mse"].get<double>(), m["heldout_pose_loss_odometry"]);
  EXPECT_DOUBLE_EQ(j["heldout_pose_mse"].get<double>(), m["heldout_pose_loss"]);
  EXPECT_FALSE(j.contains("episode_pose_error_m"));  // no episode seen yet
  // Episodes acted with trainer weights (version > 0) add their end-of-episode errors, averaged.
  learned::EpisodeSummary e;
  e.weights_version = 1;
  e.pose_error_m = 0.4, e.odometry_error_m = 0.1;
  l.add_episode("w", e);
  e.pose_error_m = 0.2, e.odometry_error_m = 0.3;
  l.add_episode("w", e);
  l.export_weights(dir);
  j = nlohmann::json::parse(std::ifstream(dir / "slam_pose.json"));
  EXPECT_NEAR(j["episode_pose_error_m"].get<double>(), 0.3, 1e-12);
  EXPECT_NEAR(j["episode_odometry_error_m"].get<double>(), 0.2, 1e-12);
  EXPECT_EQ(j["episodes"].get<int>(), 2);
  std::filesystem::remove_all(dir);
}

// --mapper-input depth: SLAM updates train the pose estimator on the projections (the mapper network is left as
// it was), no frames are kept, and the mode travels with weights and checkpoints (slam.json).
TEST(Learner, DepthMapperInputTrainsOnlyThePoseEstimator) {
  TrainerConfig c = tiny();
  c.mapper_input = networks::MapperInput::Depth;
  c.heldout_every = 4;
  c.slam_updates = 100, c.slam_per_steps = 1, c.max_credit = 1000;
  c.train_local = false;
  const auto dir = std::filesystem::temp_directory_path() / ("ans-learner-depth-" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  Learner l(c);
  l.export_weights(dir / "before");
  for (auto& s : sim_samples(30)) ASSERT_FALSE(l.add_step("w", std::move(s)).has_value());
  for (int k = 0; k < 5; ++k) ASSERT_EQ(l.train_once(), "slam");
  EXPECT_FALSE(l.memory().config().frames);
  std::map<std::string, double> m;
  for (const auto& [k, v] : l.take_metrics()) m[k] = v;
  EXPECT_EQ(m["slam_obstacle_loss"], 0.0);
  EXPECT_GT(m["slam_pose_loss"], 0.0);
  EXPECT_EQ(m["obstacle_iou"], 1.0);  // the map is the projection
  l.export_weights(dir / "after");
  EXPECT_EQ(networks::read_slam_info((dir / "after").string()), networks::MapperInput::Depth);
  const networks::Arch arch = networks::Arch::by_name("tiny");
  networks::NeuralSlam before(arch), after(arch);
  networks::load_weights(*before, (dir / "before" / "slam.pt").string());
  networks::load_weights(*after, (dir / "after" / "slam.pt").string());
  auto same = [](const torch::nn::Module& a, const torch::nn::Module& b) {
    const auto pa = a.parameters(), pb = b.parameters();
    for (std::size_t i = 0; i < pa.size(); ++i)
      if (!torch::equal(pa[i], pb[i])) return false;
    return true;
  };
  EXPECT_TRUE(same(*before->mapper, *after->mapper));
  EXPECT_FALSE(same(*before->pose, *after->pose));
  l.save(dir / "checkpoint");
  TrainerConfig rgb = c;
  rgb.mapper_input = networks::MapperInput::Rgb;
  Learner other(rgb);
  try {
    other.load(dir / "checkpoint");
    ADD_FAILURE() << "a depth checkpoint resumed as rgb";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("--mapper-input depth"), std::string::npos) << e.what();
  }
  Learner same_mode(c);
  EXPECT_NO_THROW(same_mode.load(dir / "checkpoint"));
  EXPECT_EQ(same_mode.memory().size(), l.memory().size());
  // A warm start across inputs is allowed: rgb-trained weights fine-tune as depth.
  Learner rgb_learner(rgb);
  rgb_learner.export_weights(dir / "rgb");
  Learner warm(c);
  EXPECT_NO_THROW(warm.init_weights(dir / "rgb"));
  std::filesystem::remove_all(dir);
}

TEST(TrainerRun, SlamLossFallsOnSimulatedFramesSentOverDds) {
  const std::vector<learned::StepSample> samples = sim_samples(300);
  TrainerRunConfig rc;
  rc.run_dir = std::filesystem::temp_directory_path() / ("ans-trainer-run-" + std::to_string(::getpid()));
  std::filesystem::remove_all(rc.run_dir);
  rc.learner = tiny();
  rc.learner.slam_batch = 16;
  rc.learner.slam_updates = 2, rc.learner.slam_per_steps = 1, rc.learner.max_credit = 400;
  rc.learner.slam_lr = 1e-3;
  rc.learner.heldout_every = 10;
  rc.learner.train_local = false, rc.learner.train_global = false;
  rc.dds.domain_id = 158;
  rc.metrics_every_s = 0.5;
  rc.broadcast_every = 1000;
  std::atomic<bool> stop{false};
  TrainerRunResult result;
  std::thread t([&] { result = run_trainer(rc, [&] { return stop.load(); }); });
  std::uint64_t sent = 0;
  {
    worker::TrainerLink link(rc.dds);
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    while (!link.trainer_present() && std::chrono::steady_clock::now() < deadline)
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    ASSERT_TRUE(link.trainer_present());
    for (const auto& s : samples) {
      link.publish_steps({&s, 1});
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    std::this_thread::sleep_for(std::chrono::seconds(1));
    sent = link.stats().steps_sent;
  }
  // Train on what arrived: >= 200 steps earn >= 400 updates of credit (capped at 400); wait for 350 of them
  // however slow the machine is, rather than for a fixed time (the deadline is only a net under ctest's timeout,
  // scaled with it in sanitizer builds, where TSan on one CPU makes about one update a second).
  const auto slam_updates = [&] {
    double n = 0;
    std::ifstream in(rc.run_dir / "metrics.jsonl");
    for (std::string line; std::getline(in, line);) n = nlohmann::json::parse(line).value("slam_updates", n);
    return n;
  };
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(100 * ANS_TEST_TIMEOUT_SCALE);
  while (slam_updates() < 350 && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  stop = true;
  t.join();
  // Everything the link sent arrives; on a loaded machine a burst may overrun the writer's bounded history and
  // the link drops (by design: it never blocks the worker), so the count sent is what must match.
  EXPECT_GE(sent, 200u);
  EXPECT_EQ(result.counters.steps, sent);
  EXPECT_GT(result.counters.slam_updates, 100u);
  std::vector<double> losses;
  std::ifstream in(rc.run_dir / "metrics.jsonl");
  for (std::string line; std::getline(in, line);) {
    const auto j = nlohmann::json::parse(line);
    if (j["slam_loss"].is_number()) losses.push_back(j["slam_loss"].get<double>());
  }
  ASSERT_GE(losses.size(), 3u);
  EXPECT_LT(losses.back(), 0.8 * losses.front()) << "first " << losses.front() << " last " << losses.back();
  for (const char* f : {"slam.pt", "global.pt", "local.pt", "report.html", "metrics.csv", "checkpoint/checkpoint.pt"})
    EXPECT_TRUE(std::filesystem::exists(rc.run_dir / f)) << f;
  std::filesystem::remove_all(rc.run_dir);
}

}  // namespace
}  // namespace ans::trainer
