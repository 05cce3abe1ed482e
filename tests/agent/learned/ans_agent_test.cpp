// The learned agent in the shared stack, tiny arch, in-process on inline scenes (seconds).
#include "agent/learned/ans_agent.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>

#include "agent/policies/explorer.h"
#include "common/error.h"
#include "server/service/observation_codec.h"
#include "tests/server/sim/test_scenes.h"

namespace ans::learned {
namespace {

policies::ExploreConfig explore_config(int steps, bool supervision = false) {
  policies::ExploreConfig c;
  c.sim.max_steps = steps;
  c.sim.render_threads = 2;
  c.mapper.map_size = 256;  // 12.8 m; a multiple of the tiny arch's G = 32
  c.threads = 2;
  c.supervision = supervision;
  return c;
}

AnsConfig tiny(Mode mode = Mode::Eval, LocalMode local = LocalMode::Network) {
  AnsConfig c;
  c.arch = "tiny";
  c.mode = mode;
  c.local = local;
  return c;
}

sim::EpisodeSpec episode(std::shared_ptr<const sim::SceneModel> scene, Pose2 start, std::uint64_t seed) {
  sim::EpisodeSpec e;
  e.scene = std::move(scene);
  e.T_world_start = start;
  e.seed = seed;
  e.id = "ep" + std::to_string(seed);
  return e;
}

struct Recorder final : SampleSink {
  std::vector<StepSample> steps;
  std::vector<GlobalSample> globals;
  std::vector<EpisodeSummary> episodes;
  std::function<void(std::span<const StepSample>)> hook;
  void on_round(std::span<const StepSample> s, std::span<const GlobalSample> g) override {
    steps.insert(steps.end(), s.begin(), s.end());
    globals.insert(globals.end(), g.begin(), g.end());
    if (hook) hook(s);
  }
  void on_episode(const EpisodeSummary& s) override { episodes.push_back(s); }
};

struct RunResult {
  std::vector<policies::EpisodeRecord> records;
  std::vector<mapping::MapState> maps;
};

RunResult run_ans(const std::vector<sim::EpisodeSpec>& eps, std::size_t envs, int steps) {
  const policies::ExploreConfig c = explore_config(steps);
  AnsAgent agent(envs, tiny(), c.mapper);
  policies::Explorer ex(c, motion::MotionModel::builtin("locobot"), agent, &agent);
  RunResult r;
  r.records = ex.run(eps);
  for (std::size_t e = 0; e < envs; ++e) r.maps.push_back(ex.map(e));
  return r;
}

float max_diff(const std::vector<float>& a, const std::vector<float>& b) {
  float d = a.size() == b.size() ? 0.0f : 1e9f;
  for (std::size_t i = 0; i < a.size() && i < b.size(); ++i) d = std::max(d, std::abs(a[i] - b[i]));
  return d;
}

TEST(AnsAgent, BatchedRoundsEqualOneEnvAtATime) {
  const auto scene = sim::SceneModel::build(sim::testing::box_room(5.0f, 4.0f));
  std::vector<sim::EpisodeSpec> eps;
  for (std::uint64_t k = 0; k < 3; ++k) eps.push_back(episode(scene, {1.0 + k, 1.0 + 0.5 * k, 0.7 * k}, 20 + k));
  const RunResult batched = run_ans(eps, 3, 40);
  for (std::size_t k = 0; k < 3; ++k) {
    const RunResult single = run_ans({eps[k]}, 1, 40);
    const policies::EpisodeRecord &a = batched.records[k], &b = single.records[0];
    ASSERT_EQ(a.true_trajectory.size(), b.true_trajectory.size());
    for (std::size_t t = 0; t < a.true_trajectory.size(); ++t) {
      ASSERT_EQ(a.true_trajectory[t].x, b.true_trajectory[t].x) << "episode " << k << " step " << t;
      ASSERT_NEAR(a.estimated_trajectory[t].x, b.estimated_trajectory[t].x, 1e-4);
      ASSERT_NEAR(a.estimated_trajectory[t].theta, b.estimated_trajectory[t].theta, 1e-4);
    }
    EXPECT_EQ(a.goals.size(), b.goals.size());
    EXPECT_LT(max_diff(batched.maps[k].obstacle.data, single.maps[0].obstacle.data), 1e-4f);
    EXPECT_LT(max_diff(batched.maps[k].explored.data, single.maps[0].explored.data), 1e-4f);
  }
}

// Every round's prediction lands in the stack's MapState at the pose estimate (bilinear, element-wise max): a map
// rebuilt from the predictions and poses alone equals the agent's, and the first view lies in front of the start.
TEST(AnsAgent, PredictionsLandInTheMapStateAtTheEstimatedPose) {
  const auto scene = sim::SceneModel::build(sim::testing::box_room(5.0f, 4.0f));
  policies::ExploreConfig c = explore_config(12);
  AnsConfig ac = tiny();
  ac.pose_estimator = false;
  AnsAgent agent(1, ac, c.mapper);
  policies::Explorer ex(c, motion::MotionModel::builtin("locobot"), agent, &agent);
  mapping::MapperConfig mc = c.mapper;
  mc.projection.vision_range = agent.vision_range();
  mc.bilinear = true;
  const mapping::Mapper reference(mc);
  mapping::MapState rebuilt;
  reference.reset(rebuilt);
  Recorder rec;
  int rounds = 0;
  rec.hook = [&](std::span<const StepSample> s) {
    ASSERT_EQ(s.size(), 1u);
    reference.aggregate(rebuilt, agent.prediction(0), ex.T_map_agent(0));
    if (s[0].step == 0) {
      // Explored mass only in the V x V patch ahead of the start (facing +x): x in [0, V c], |y| <= V c / 2.
      const nav::Grid<float>& g = ex.map(0).explored;
      const double reach = agent.vision_range() * 0.05;
      double mass = 0.0;
      for (int iy = 0; iy < g.height(); ++iy)
        for (int ix = 0; ix < g.width(); ++ix) {
          if (g.at(ix, iy) == 0.0f) continue;
          const Eigen::Vector2d p = g.spec.center_of(ix, iy);
          mass += g.at(ix, iy);
          EXPECT_GT(p.x(), -0.06);
          EXPECT_LT(p.x(), reach + 0.06);
          EXPECT_LT(std::abs(p.y()), 0.5 * reach + 0.06);
        }
      EXPECT_GT(mass, 10.0);
    }
    ++rounds;
  };
  agent.set_sink(&rec);
  const auto records = ex.run(std::vector<sim::EpisodeSpec>{episode(scene, {1.0, 2.0, 0.0}, 5)});
  EXPECT_EQ(rounds, 13);
  EXPECT_EQ(max_diff(rebuilt.obstacle.data, ex.map(0).obstacle.data), 0.0f);
  EXPECT_EQ(max_diff(rebuilt.explored.data, ex.map(0).explored.data), 0.0f);
  // Without the pose estimator the estimate is the dead-reckoned odometry.
  const policies::EpisodeRecord& r = records.at(0);
  Pose2 dr = r.T_world_map;
  for (const StepSample& s : rec.steps)
    if (s.step > 0) dr = dr * s.odometry;
  EXPECT_NEAR(r.estimated_trajectory.back().x, dr.x, 1e-9);
  EXPECT_NEAR(r.estimated_trajectory.back().y, dr.y, 1e-9);
}

TEST(AnsAgent, SamplesCoverEveryStepAndEveryDecision) {
  const auto scene = sim::SceneModel::build(sim::testing::box_room(5.0f, 4.0f));
  const policies::ExploreConfig c = explore_config(60, /*supervision=*/true);
  AnsConfig ac = tiny(Mode::Train);
  ASSERT_FALSE(ac.new_goal_when_reached);  // the default: decisions on the schedule only, steps 0, 25, 50
  AnsAgent agent(1, ac, c.mapper);
  policies::Explorer ex(c, motion::MotionModel::builtin("locobot"), agent, &agent);
  Recorder rec;
  std::vector<std::uint8_t> bits(2 * 64 * 64 / 8);
  int mismatched = 0;
  double first_covered = -1.0;
  rec.hook = [&](std::span<const StepSample> s) {
    service::codec::pack_bits(ex.simulator().gt_projection(0), bits);
    mismatched += s[0].proj_bits != bits;
    const sim::StepResult& res = ex.simulator().result(0);
    if (s[0].step == 0) first_covered = res.covered_m2;
    mismatched += std::abs(s[0].true_change.x - static_cast<float>(res.true_delta.x)) > 1e-6;
  };
  agent.set_sink(&rec);
  const auto records = ex.run(std::vector<sim::EpisodeSpec>{episode(scene, {1.0, 1.0, 0.3}, 9)});
  ASSERT_EQ(rec.steps.size(), 61u);
  EXPECT_EQ(mismatched, 0);
  for (std::size_t t = 0; t < rec.steps.size(); ++t) {
    const StepSample& s = rec.steps[t];
    EXPECT_EQ(s.step, static_cast<int>(t));
    EXPECT_EQ(s.episode, rec.steps[0].episode);
    EXPECT_TRUE(s.has_supervision);
    EXPECT_EQ(s.rgb.size(), 64u * 64u * 3u);  // the network's frame (128 downscaled to the tiny arch's 64)
    if (t + 1 < rec.steps.size()) {
      EXPECT_GE(s.expert_action, 0);
      EXPECT_LE(s.expert_action, 2);
      EXPECT_LT(s.local_bins[0], 72);
      EXPECT_LT(s.local_bins[1], 24);
      EXPECT_EQ(s.local_bins[2], std::min<int>(t % 25, 24));
    } else {
      EXPECT_EQ(s.expert_action, -1);
    }
  }
  ASSERT_EQ(rec.globals.size(), 3u);  // decisions at steps 0, 25, 50
  double rewards = 0.0;
  for (std::size_t d = 0; d < 3; ++d) {
    const GlobalSample& g = rec.globals[d];
    EXPECT_EQ(g.decision, static_cast<int>(d));
    EXPECT_EQ(g.G, 32);
    EXPECT_EQ(g.maps.size(), 8u * 32u * 32u);
    EXPECT_EQ(g.done, d == 2);
    EXPECT_GE(g.reward, 0.0f);
    EXPECT_TRUE(std::isfinite(g.log_prob));
    rewards += g.reward;
  }
  EXPECT_NE(rec.globals[0].action[0], rec.globals[1].action[0]);
  // Rewards: 0.02 x the m2 covered after the first decision (the first view is not the policy's doing).
  EXPECT_NEAR(rewards, 0.02 * (records[0].covered_m2() - first_covered), 1e-4);
  ASSERT_EQ(rec.episodes.size(), 1u);
  const EpisodeSummary& e = rec.episodes[0];
  EXPECT_EQ(e.steps, 60);
  EXPECT_DOUBLE_EQ(e.covered_m2, records[0].covered_m2());
  EXPECT_GT(e.network_ms, 0.0);
  EXPECT_GE(e.step_ms, e.network_ms * 0.5);
  EXPECT_GE(e.pose_error_m, 0.0);
  EXPECT_GT(e.odometry_error_m, 0.0);  // locobot noise
}

// --mapper-input depth: every round's egocentric map is the depth frame's projection (the simulator's own
// ground-truth patch, cropped to the tiny arch's V = 32; the depth travels at millimetre resolution, so a few
// boundary cells may differ); with the mapper network on RGB (random weights) it is not.
TEST(AnsAgent, DepthMapperInputMapsTheDepthProjection) {
  const auto scene = sim::SceneModel::build(sim::testing::box_room(5.0f, 4.0f));
  for (const networks::MapperInput input : {networks::MapperInput::Depth, networks::MapperInput::Rgb}) {
    const policies::ExploreConfig c = explore_config(20);
    AnsConfig ac = tiny();
    ac.mapper_input = input;
    AnsAgent agent(1, ac, c.mapper);
    policies::Explorer ex(c, motion::MotionModel::builtin("locobot"), agent, &agent);
    const int V = agent.vision_range(), Vs = 64;
    ASSERT_EQ(V, 32);
    std::size_t differing = 0, cells = 0;
    double mass = 0.0;
    Recorder rec;
    rec.hook = [&](std::span<const StepSample>) {
      const std::span<const float> gt = ex.simulator().gt_projection(0);
      ASSERT_EQ(gt.size(), static_cast<std::size_t>(2 * Vs * Vs));
      const std::span<const float> p = agent.prediction(0);
      for (int ch = 0; ch < 2; ++ch)
        for (int i = 0; i < V; ++i)
          for (int j = 0; j < V; ++j) {
            const float want = gt[ch * Vs * Vs + (Vs - V + i) * Vs + (Vs - V) / 2 + j];
            const float got = p[ch * V * V + i * V + j];
            differing += std::abs(want - got) > 0.1f;
            mass += want;
            ++cells;
          }
    };
    agent.set_sink(&rec);
    ex.run(std::vector<sim::EpisodeSpec>{episode(scene, {1.0, 2.0, 0.0}, 5)});
    ASSERT_EQ(cells, 21u * 2 * V * V);
    EXPECT_GT(mass, 200.0);
    if (input == networks::MapperInput::Depth) {
      EXPECT_LT(differing, cells / 100) << differing << " of " << cells << " cells differ";
    } else {
      EXPECT_GT(differing, cells / 10) << "an untrained RGB mapper cannot reproduce the projection";
    }
  }
}

// slam.json records the mapper input; an agent refuses weights trained for the other one, in both directions.
TEST(AnsAgent, WeightsOfTheOtherMapperInputAreRefused) {
  const mapping::MapperConfig map = explore_config(1).mapper;
  AnsConfig depth = tiny();
  depth.mapper_input = networks::MapperInput::Depth;
  AnsAgent rgb_agent(1, tiny(), map), depth_agent(1, depth, map);
  const std::string rgb_dir = ::testing::TempDir() + "/ans_weights_rgb", depth_dir = ::testing::TempDir() + "/ans_weights_depth";
  rgb_agent.save_weights_dir(rgb_dir);
  depth_agent.save_weights_dir(depth_dir);
  EXPECT_EQ(networks::read_slam_info(depth_dir), networks::MapperInput::Depth);
  EXPECT_NO_THROW(rgb_agent.load_weights_dir(rgb_dir));
  EXPECT_NO_THROW(depth_agent.load_weights_dir(depth_dir));
  try {
    depth_agent.load_weights_dir(rgb_dir);
    ADD_FAILURE() << "rgb weights loaded into a depth agent";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("--mapper-input rgb"), std::string::npos) << e.what();
  }
  EXPECT_THROW(rgb_agent.load_weights_dir(depth_dir), Error);
  // A folder without slam.json holds rgb weights (every folder written before the option).
  std::filesystem::remove(rgb_dir + "/slam.json");
  EXPECT_NO_THROW(rgb_agent.load_weights_dir(rgb_dir));
  EXPECT_THROW(depth_agent.load_weights_dir(rgb_dir), Error);
  std::ofstream(depth_dir + "/slam.json") << "{\"mapper_input\": \"lidar\"}";
  EXPECT_THROW(networks::read_slam_info(depth_dir), Error);
}

TEST(AnsAgent, NewWeightsApplyAtTheNextRoundAndBadBlobsKeepTheOld) {
  const mapping::MapperConfig map = explore_config(1).mapper;
  AnsConfig other = tiny();
  other.seed = 2;
  AnsAgent donor(1, other, map);
  const std::string slam = donor.weights_bytes("slam");
  const auto scene = sim::SceneModel::build(sim::testing::box_room(5.0f, 4.0f));
  const policies::ExploreConfig c = explore_config(20);
  AnsAgent agent(1, tiny(), c.mapper);
  ASSERT_NE(agent.weights_bytes("slam"), slam);
  policies::Explorer ex(c, motion::MotionModel::builtin("locobot"), agent, &agent);
  Recorder rec;
  bool accepted = false;
  std::uint64_t version_at_apply = 99;
  rec.hook = [&](std::span<const StepSample> s) {
    if (s[0].step != 10) return;
    accepted = agent.apply_weights("slam", 7, slam);  // mid-episode, from "another thread"'s point of view
    version_at_apply = agent.weights_version("slam");
  };
  agent.set_sink(&rec);
  ex.run(std::vector<sim::EpisodeSpec>{episode(scene, {1.0, 1.0, 0.3}, 4)});
  EXPECT_TRUE(accepted);
  EXPECT_EQ(version_at_apply, 0u);  // not before the next round
  ASSERT_EQ(rec.steps.size(), 21u);
  for (const StepSample& s : rec.steps) EXPECT_EQ(s.weights_version, s.step <= 10 ? 0u : 7u) << s.step;
  EXPECT_EQ(agent.weights_version("slam"), 7u);
  EXPECT_EQ(agent.weights_bytes("slam"), slam);
  // Corrupt, mismatched and unknown blobs: logged, rejected, the weights in use stay.
  EXPECT_FALSE(agent.apply_weights("slam", 8, "not a weights archive"));
  EXPECT_FALSE(agent.apply_weights("slam", 9, donor.weights_bytes("global")));
  EXPECT_FALSE(agent.apply_weights("critic", 10, slam));
  ex.run(std::vector<sim::EpisodeSpec>{episode(scene, {1.0, 1.0, 0.3}, 5)});
  EXPECT_EQ(agent.weights_version("slam"), 7u);
  EXPECT_EQ(agent.weights_bytes("slam"), slam);
}

TEST(AnsAgent, WeightsDirRoundTripsAndMissingFilesKeepTheInitialWeights) {
  const mapping::MapperConfig map = explore_config(1).mapper;
  AnsConfig other = tiny();
  other.seed = 3;
  AnsAgent a(1, tiny(), map), b(1, other, map);
  const std::string dir = ::testing::TempDir() + "/ans_weights_dir";
  b.save_weights_dir(dir);
  std::filesystem::remove(dir + "/local.pt");
  const std::string local_before = a.weights_bytes("local");
  a.load_weights_dir(dir);
  EXPECT_EQ(a.weights_bytes("slam"), b.weights_bytes("slam"));
  EXPECT_EQ(a.weights_bytes("global"), b.weights_bytes("global"));
  EXPECT_EQ(a.weights_bytes("local"), local_before);
  EXPECT_THROW(a.load_weights_dir(dir + "/nope"), Error);
}

// The trainer's slam_pose.json verdict: an estimator no better than raw odometry on held-out pairs is not applied
// (unless pose_if_better is off, the reference's behaviour); a better one, or a folder without the file, is.
TEST(AnsAgent, PoseCorrectionFollowsTheWeightsVerdict) {
  const mapping::MapperConfig map = explore_config(1).mapper;
  const std::string dir = ::testing::TempDir() + "/ans_weights_verdict";
  AnsAgent source(1, tiny(), map);
  source.save_weights_dir(dir);
  std::filesystem::remove(dir + "/slam_pose.json");
  auto verdict = [&](double pose, double odometry) {
    std::ofstream(dir + "/slam_pose.json") << "{\"heldout_pose_mse\": " << pose << ", \"heldout_odometry_mse\": "
                                            << odometry << "}";
  };
  auto used = [&](bool if_better) {
    AnsConfig c = tiny();
    c.pose_if_better = if_better;
    AnsAgent a(1, c, map);
    a.load_weights_dir(dir);
    return a.pose_correction_used();
  };
  EXPECT_TRUE(used(true));  // no verdict: the reference
  verdict(2e-4, 1e-4);
  EXPECT_FALSE(used(true));
  EXPECT_TRUE(used(false));
  verdict(5e-5, 1e-4);
  EXPECT_TRUE(used(true));
  // Better per step but drifting further over episodes (a biased estimator): odometry.
  std::ofstream(dir + "/slam_pose.json") << "{\"heldout_pose_mse\": 3e-5, \"heldout_odometry_mse\": 1e-4, "
                                            "\"episode_pose_error_m\": 0.34, \"episode_odometry_error_m\": 0.09}";
  EXPECT_FALSE(used(true));
  std::ofstream(dir + "/slam_pose.json") << "{\"heldout_pose_mse\": 1}";
  EXPECT_THROW(used(true), Error);
}

// Training: the imitation target plans on the ground truth from the true pose toward the predicted plan's
// short-term goal. An untrained mapper predicts a wrong map, so the expert disagrees with the acting (predicted
// map) deterministic policy, and it varies over the episode (the old target, planned on the predicted map, was a
// constant). Eval (no supervision): no target.
TEST(AnsAgent, ExpertFollowsTheGroundTruthInTrainingAndIsAbsentInEval) {
  const auto scene = sim::SceneModel::build(sim::testing::box_room(6.0f, 1.2f));  // a corridor
  for (const bool supervision : {true, false}) {
    const policies::ExploreConfig c = explore_config(60, supervision);
    AnsConfig ac = tiny(supervision ? Mode::Train : Mode::Eval, LocalMode::Deterministic);
    ac.pose_estimator = false;
    AnsAgent agent(1, ac, c.mapper);
    policies::Explorer ex(c, motion::MotionModel::builtin("locobot"), agent, &agent);
    Recorder rec;
    std::vector<int> acted;  // acted[t] = the action taken after step t (seen in the next round)
    rec.hook = [&](std::span<const StepSample> s) {
      if (s[0].step > 0) acted.push_back(static_cast<int>(ex.stack().action(0)));
    };
    agent.set_sink(&rec);
    ex.run(std::vector<sim::EpisodeSpec>{episode(scene, {0.6, 0.6, 0.2}, 3)});
    ASSERT_EQ(rec.steps.size(), 61u);
    ASSERT_EQ(acted.size(), 60u);
    int counts[3] = {0, 0, 0}, disagree = 0;
    for (std::size_t t = 0; t + 1 < rec.steps.size(); ++t) {
      const int a = rec.steps[t].expert_action;
      if (!supervision) {
        EXPECT_EQ(a, -1) << t;
        continue;
      }
      ASSERT_GE(a, 0) << t;
      ASSERT_LE(a, 2) << t;
      ++counts[a];
      disagree += a != acted[t];
    }
    EXPECT_EQ(rec.steps.back().expert_action, -1);
    if (!supervision) continue;
    EXPECT_GE((counts[0] > 0) + (counts[1] > 0) + (counts[2] > 0), 2);
    EXPECT_GT(disagree, 0);
    EXPECT_GE(agent.timing().expert_ms, 0.0);
  }
}

// ExpertFrame::Estimate: the expert stands where the agent believes it is, so on open ground its label follows the
// angle the local policy is given (turn beyond 15 deg, else forward); the reference's true-pose expert drifts
// away from those inputs as odometry noise accumulates (here 8x the LoCoBot noise, raw odometry).
TEST(AnsAgent, EstimateFrameExpertAgreesWithThePolicysInputs) {
  const auto scene = sim::SceneModel::build(sim::testing::box_room(9.0f, 9.0f));
  auto agreement = [&](ExpertFrame frame) {
    policies::ExploreConfig c = explore_config(150, true);
    c.sim.noise_multiplier = 8.0;
    AnsConfig ac = tiny(Mode::Train, LocalMode::Deterministic);
    ac.pose_estimator = false;
    ac.expert_frame = frame;
    AnsAgent agent(1, ac, c.mapper);
    policies::Explorer ex(c, motion::MotionModel::builtin("locobot"), agent, &agent);
    Recorder rec;
    agent.set_sink(&rec);
    ex.run(std::vector<sim::EpisodeSpec>{episode(scene, {4.5, 4.5, 0.3}, 5)});
    int agree = 0, n = 0;
    for (const StepSample& s : rec.steps) {
      if (s.expert_action < 0 || s.local_bins[1] == 0) continue;  // no label, or at the goal
      double a = s.local_bins[0] * 5.0 + 2.5;
      if (a > 180.0) a -= 360.0;
      const int rule = a > 15.0 ? 1 : a < -15.0 ? 2 : 0;
      agree += rule == s.expert_action;
      ++n;
    }
    EXPECT_GT(n, 50);
    return n > 0 ? static_cast<double>(agree) / n : 0.0;
  };
  const double estimate = agreement(ExpertFrame::Estimate), truth = agreement(ExpertFrame::True);
  EXPECT_GT(estimate, 0.85) << "true-pose expert: " << truth;
  EXPECT_LT(truth, estimate - 0.1) << "estimate-frame expert: " << estimate;
  EXPECT_EQ(parse_expert_frame("estimate"), ExpertFrame::Estimate);
  EXPECT_THROW(parse_expert_frame("truth"), Error);
}

// The ablation "ANS w/o global policy": FBE's goals on the agent's own (predicted) map drive the planner; eval only.
TEST(AnsAgent, FrontierGoalsReplaceTheGlobalPolicysInEvalOnly) {
  EXPECT_EQ(parse_goal_choice("frontier"), GoalChoice::Frontier);
  AnsConfig train = tiny(Mode::Train);
  train.eval_goals = GoalChoice::Frontier;
  EXPECT_THROW(train.validate(), Error);
  const auto scene = sim::SceneModel::build(sim::testing::box_room(5.0f, 4.0f));
  const policies::ExploreConfig c = explore_config(40);
  auto goals = [&](GoalChoice choice) {
    AnsConfig ac = tiny(Mode::Eval, LocalMode::Deterministic);
    ac.eval_goals = choice;
    AnsAgent agent(1, ac, c.mapper);
    policies::Explorer ex(c, motion::MotionModel::builtin("locobot"), agent, &agent);
    std::vector<Eigen::Vector2d> out;
    Recorder rec;
    rec.hook = [&](std::span<const StepSample>) {
      if (const auto g = agent.long_term_goal(0)) out.push_back(*g);
    };
    agent.set_sink(&rec);
    ex.run(std::vector<sim::EpisodeSpec>{episode(scene, {1.0, 1.0, 0.3}, 4)});
    return out;
  };
  const auto network = goals(GoalChoice::Mean), frontier = goals(GoalChoice::Frontier);
  ASSERT_FALSE(network.empty());
  ASSERT_FALSE(frontier.empty());
  int differ = 0;
  for (std::size_t i = 0; i < std::min(network.size(), frontier.size()); ++i)
    differ += (network[i] - frontier[i]).norm() > 0.05;
  EXPECT_GT(differ, 0) << "frontier goals never replaced the global policy's";
}

// Weights from a folder drive the networks: an agent with seed 1 that loads seed 3's folder predicts what seed 3
// predicts, not what seed 1 does.
TEST(AnsAgent, WeightsFromADirChangeThePredictions) {
  const auto scene = sim::SceneModel::build(sim::testing::box_room(5.0f, 4.0f));
  const policies::ExploreConfig c = explore_config(3);
  auto first_prediction = [&](std::uint64_t seed, const std::string& dir) {
    AnsConfig ac = tiny();
    ac.seed = seed;
    AnsAgent agent(1, ac, c.mapper);
    if (!dir.empty()) agent.load_weights_dir(dir);
    policies::Explorer ex(c, motion::MotionModel::builtin("locobot"), agent, &agent);
    Recorder rec;
    std::vector<float> pred;
    rec.hook = [&](std::span<const StepSample> s) {
      if (s[0].step == 0) pred.assign(agent.prediction(0).begin(), agent.prediction(0).end());
    };
    agent.set_sink(&rec);
    ex.run(std::vector<sim::EpisodeSpec>{episode(scene, {1.0, 1.0, 0.3}, 4)});
    return pred;
  };
  const std::string dir = ::testing::TempDir() + "/ans_weights_seed3";
  {
    AnsConfig ac = tiny();
    ac.seed = 3;
    AnsAgent(1, ac, c.mapper).save_weights_dir(dir);
  }
  const std::vector<float> seed1 = first_prediction(1, ""), seed3 = first_prediction(3, ""),
                           loaded = first_prediction(1, dir);
  ASSERT_EQ(seed1.size(), seed3.size());
  EXPECT_GT(max_diff(seed1, seed3), 1e-3f);
  EXPECT_LT(max_diff(loaded, seed3), 1e-5f);
  EXPECT_GT(max_diff(loaded, seed1), 1e-3f);
}

// PointGoal (the paper's transfer): the episode's goal replaces the global policy; with the depth projection as
// its map the agent plans around a wall, goes through the gap and stops within 0.2 m (noise off: estimate = truth).
// An episode without a goal is refused.
TEST(AnsAgent, PointGoalsReplaceTheGlobalPolicyAndTheAgentStopsAtTheGoal) {
  scene::Mesh m = sim::testing::box_room(6.0f, 4.0f);
  const int wall = sim::testing::add_material(m, "wall_paint", {0.9f, 0.9f, 0.85f});
  sim::testing::add_box(m, {2.9f, 0.0f, 0.0f}, {3.1f, 3.0f, 2.5f}, wall);  // gap at y in [3, 4]
  const auto scene = sim::SceneModel::build(std::move(m));
  policies::ExploreConfig c = explore_config(500);
  c.sim.noise_multiplier = 0.0;
  AnsConfig ac = tiny(Mode::Eval, LocalMode::Deterministic);
  ac.mapper_input = networks::MapperInput::Depth;
  ac.eval_goals = GoalChoice::Point;
  ac.pose_estimator = false;
  AnsAgent agent(1, ac, c.mapper);
  policies::Explorer ex(c, motion::MotionModel::builtin("locobot"), agent, &agent);
  sim::EpisodeSpec e = episode(scene, {1.0, 1.0, 0.0}, 1);
  e.goal = Eigen::Vector2d(5.0, 1.0);
  const auto records = ex.run(std::vector<sim::EpisodeSpec>{e});
  EXPECT_TRUE(records[0].stopped);
  EXPECT_LT(records[0].goal_distance_m, 0.2);
  EXPECT_LT(records[0].steps, 500);
  double max_y = 0.0;
  for (const Pose2& p : records[0].true_trajectory) max_y = std::max(max_y, p.y);
  EXPECT_GT(max_y, 3.0);  // went through the gap
  AnsAgent no_goal(1, ac, c.mapper);
  policies::Explorer ex2(c, motion::MotionModel::builtin("locobot"), no_goal, &no_goal);
  EXPECT_THROW(ex2.run(std::vector<sim::EpisodeSpec>{episode(scene, {1.0, 1.0, 0.0}, 2)}), Error);
  AnsConfig train = ac;
  train.mode = Mode::Train;
  EXPECT_THROW(train.validate(), Error);
}

TEST(AnsAgent, DeterministicLocalPolicyExploresARoom) {
  const auto scene = sim::SceneModel::build(sim::testing::box_room(5.0f, 4.0f));
  const policies::ExploreConfig c = explore_config(100);
  AnsConfig ac = tiny(Mode::Eval, LocalMode::Deterministic);
  ac.pose_estimator = false;  // untrained corrections are noise; the map and planner are under test here
  AnsAgent agent(2, ac, c.mapper);
  policies::Explorer ex(c, motion::MotionModel::builtin("locobot"), agent, &agent);
  const auto records = ex.run(std::vector<sim::EpisodeSpec>{episode(scene, {1.0, 1.0, 0.3}, 1),
                                                            episode(scene, {4.0, 3.0, 2.0}, 2)});
  for (const auto& r : records) {
    EXPECT_EQ(r.steps, 100);
    EXPECT_GT(r.covered_m2(), r.curve_m2.front());  // it moved and saw more than the first view
    EXPECT_GE(r.goals.size(), 4u);                  // a goal every 25 steps
  }
  EXPECT_EQ(agent.timing().env_steps, 2u * 101u);
  EXPECT_GT(agent.timing().network_ms, 0.0);
}


// Untrained tiny agent, deterministic local policy, goals sampled (eval's default): with new_goal_when_reached a
// goal reached before the next scheduled decision brings a new decision at once, so the agent keeps moving instead
// of turning in place; off (the default, the reference's schedule) decisions come only every 25 steps.
TEST(AnsAgent, AReachedGoalBringsANewDecisionInsteadOfTurningInPlace) {
  const auto scene = sim::SceneModel::build(sim::testing::box_room(6.0f, 5.0f));
  const policies::ExploreConfig c = explore_config(100);
  auto run = [&](bool new_goal, AnsTiming* timing) {
    AnsConfig ac = tiny(Mode::Eval, LocalMode::Deterministic);
    ac.pose_estimator = false;
    ac.new_goal_when_reached = new_goal;
    AnsAgent agent(1, ac, c.mapper);
    policies::Explorer ex(c, motion::MotionModel::builtin("locobot"), agent, &agent);
    const auto records = ex.run(std::vector<sim::EpisodeSpec>{episode(scene, {1.5, 1.5, 0.3}, 7)});
    *timing = agent.timing();
    return records.at(0);
  };
  AnsTiming t_keep, t_new;
  const policies::EpisodeRecord keep = run(false, &t_keep), fresh = run(true, &t_new);
  std::printf("[goals] keep: %zu goals, %.2f m, %.2f m2; new goal when reached: %zu goals (%llu early), %.2f m, %.2f m2\n",
              keep.goals.size(), keep.path_length_m, keep.covered_m2(), fresh.goals.size(),
              static_cast<unsigned long long>(t_new.early_decisions), fresh.path_length_m, fresh.covered_m2());
  EXPECT_EQ(t_keep.early_decisions, 0u);
  EXPECT_LE(keep.goals.size(), 5u);  // steps 0, 25, 50, 75 (and 100)
  EXPECT_GT(t_new.early_decisions, 0u);
  EXPECT_GT(fresh.goals.size(), keep.goals.size());
  EXPECT_GT(fresh.path_length_m, keep.path_length_m) << "keep " << keep.path_length_m << " m, new goals "
                                                     << fresh.path_length_m << " m";
}

// Eval goals: sampled by default (the reference samples in eval too), reproducibly per episode seed; the mean on
// request, which the untrained policy places at a near-constant offset from the agent.
TEST(AnsAgent, EvalGoalsAreSampledReproduciblyOrTheMeanOnRequest) {
  const auto scene = sim::SceneModel::build(sim::testing::box_room(6.0f, 5.0f));
  const policies::ExploreConfig c = explore_config(60);
  auto goals = [&](GoalChoice choice, std::uint64_t seed) {
    AnsConfig ac = tiny(Mode::Eval, LocalMode::Deterministic);
    ac.pose_estimator = false;
    ac.eval_goals = choice;
    AnsAgent agent(1, ac, c.mapper);
    policies::Explorer ex(c, motion::MotionModel::builtin("locobot"), agent, &agent);
    return ex.run(std::vector<sim::EpisodeSpec>{episode(scene, {1.5, 1.5, 0.3}, seed)}).at(0).goals;
  };
  const auto a = goals(GoalChoice::Sample, 3), b = goals(GoalChoice::Sample, 3), other = goals(GoalChoice::Sample, 4);
  ASSERT_FALSE(a.empty());
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) EXPECT_EQ(a[i], b[i]) << i;
  EXPECT_NE(a.front(), other.front());
  const auto m3 = goals(GoalChoice::Mean, 3), m4 = goals(GoalChoice::Mean, 4);
  ASSERT_FALSE(m3.empty());
  EXPECT_EQ(m3.front(), m4.front());  // the mean does not depend on the episode seed
  EXPECT_THROW(parse_goal_choice("median"), Error);
}

}  // namespace
}  // namespace ans::learned
