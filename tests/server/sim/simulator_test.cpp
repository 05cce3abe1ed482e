#include "server/sim/simulator.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "common/error.h"
#include "tests/server/sim/test_scenes.h"

namespace ans::sim {
namespace {

using motion::Action;

std::shared_ptr<const SceneModel> room(float w = 10.0f, float d = 10.0f) {
  SceneModelOptions o;
  return SceneModel::build(testing::box_room(w, d, "floor_wood", "floor_carpet"), o);
}

SimConfig small_config(double noise = 1.0) {
  SimConfig c;
  c.camera.width = c.camera.height = 16;  // motion tests do not need pictures
  c.noise_multiplier = noise;
  c.ground_truth = false;
  c.render_threads = 1;
  return c;
}

EpisodeSpec episode(std::shared_ptr<const SceneModel> scene, Pose2 start, uint64_t seed, uint64_t stream = 0) {
  EpisodeSpec e;
  e.scene = std::move(scene);
  e.T_world_start = start;
  e.seed = seed;
  e.stream = stream;
  e.id = "test";
  return e;
}

struct Stats {
  double n = 0, sum = 0, sum2 = 0;
  void add(double v) { n += 1, sum += v, sum2 += v * v; }
  double mean() const { return sum / n; }
  double stddev() const { return std::sqrt(std::max(0.0, sum2 / n - mean() * mean())); }
};

TEST(Simulator, OpenSpaceStepsMatchTheLocobotModel) {
  const auto scene = room();
  Simulator sim(small_config(), motion::MotionModel::builtin("locobot"), 1);
  Stats fwd, left, right;
  for (int ep = 0; ep < 60; ++ep) {
    // 8 forward steps (2 m) from the centre in any direction stay in open space; then some turns.
    sim.reset(0, episode(scene, {5.0, 5.0, ep * 0.7}, 1000 + ep));
    for (int k = 0; k < 8; ++k) {
      sim.step(std::vector<Action>{Action::Forward});
      ASSERT_FALSE(sim.result(0).collided);
      fwd.add(std::hypot(sim.result(0).true_delta.x, sim.result(0).true_delta.y));
    }
    for (int k = 0; k < 4; ++k) {
      sim.step(std::vector<Action>{Action::TurnLeft});
      left.add(rad2deg(sim.result(0).true_delta.theta));
      sim.step(std::vector<Action>{Action::TurnRight});
      right.add(rad2deg(sim.result(0).true_delta.theta));
    }
  }
  EXPECT_NEAR(fwd.mean(), 0.245, 0.003);
  EXPECT_NEAR(left.mean(), 11.5, 0.6);
  EXPECT_NEAR(right.mean(), -11.1, 0.6);
}

TEST(Simulator, NoiseOffIsExactlyTheCommand) {
  const auto scene = room();
  Simulator sim(small_config(0.0), motion::MotionModel::builtin("locobot"), 1);
  sim.reset(0, episode(scene, {5.0, 5.0, 0.3}, 7));
  sim.step(std::vector<Action>{Action::Forward});
  EXPECT_NEAR(sim.result(0).true_delta.x, 0.25, 1e-9);
  EXPECT_NEAR(sim.result(0).true_delta.y, 0.0, 1e-9);
  EXPECT_NEAR(sim.result(0).odometry.x, 0.25, 1e-9);
  EXPECT_NEAR(sim.state(0).T_world_agent.x, 5.0 + 0.25 * std::cos(0.3), 1e-9);
  sim.step(std::vector<Action>{Action::TurnLeft});
  EXPECT_NEAR(rad2deg(sim.result(0).true_delta.theta), 10.0, 1e-9);
  sim.step(std::vector<Action>{Action::TurnRight});
  EXPECT_NEAR(rad2deg(sim.result(0).true_delta.theta), -10.0, 1e-9);
  EXPECT_NEAR(sim.state(0).T_world_odom.theta, sim.state(0).T_world_agent.theta, 1e-12);
}

TEST(Simulator, SlidesAlongAWallWhenWalkingIntoItAtAnAngle) {
  const auto scene = room(4.0f, 4.0f);
  Simulator sim(small_config(0.0), motion::MotionModel::builtin("locobot"), 1);
  // Facing 30 deg into the south wall (inner face y = 0; the robot centre stays >= 0.1 m from it).
  sim.reset(0, episode(scene, {1.0, 0.3, deg2rad(-30.0)}, 1));
  int collided = 0;
  for (int k = 0; k < 8; ++k) {
    sim.step(std::vector<Action>{Action::Forward});
    collided += sim.result(0).collided;
    const Pose2& p = sim.state(0).T_world_agent;
    EXPECT_GE(p.y, 0.1 - 0.02);
  }
  EXPECT_GE(collided, 6);
  const Pose2& p = sim.state(0).T_world_agent;
  // Kept the tangential part: about 8 x 0.25 cos 30 = 1.73 m east (less the first steps' normal part).
  EXPECT_GT(p.x, 1.0 + 1.5);
  EXPECT_LT(p.y, 0.16);
}

TEST(Simulator, OdometryErrorMatchesTheModel) {
  const auto scene = room();
  const motion::MotionModel model = motion::MotionModel::builtin("locobot");
  Simulator sim(small_config(), model, 1);
  Stats ex, ey, et;
  for (int ep = 0; ep < 100; ++ep) {
    sim.reset(0, episode(scene, {5.0, 5.0, ep * 0.37}, 50 + ep));
    for (int k = 0; k < 8; ++k) {
      sim.step(std::vector<Action>{Action::Forward});
      const StepResult& r = sim.result(0);
      ex.add(r.odometry.x - r.true_delta.x);
      ey.add(r.odometry.y - r.true_delta.y);
      et.add(wrap_angle(r.odometry.theta - r.true_delta.theta));
    }
  }
  const motion::Vec3 mean = model.action(Action::Forward).odometry.mean();
  const motion::Mat3 cov = model.action(Action::Forward).odometry.covariance();
  const double n = ex.n;
  // Means within 4 standard errors, standard deviations within 15%.
  EXPECT_NEAR(ex.mean(), mean[0], 4 * std::sqrt(cov[0] / n));
  EXPECT_NEAR(ey.mean(), mean[1], 4 * std::sqrt(cov[4] / n));
  EXPECT_NEAR(et.mean(), mean[2], 4 * std::sqrt(cov[8] / n));
  EXPECT_NEAR(ex.stddev(), std::sqrt(cov[0]), 0.15 * std::sqrt(cov[0]));
  EXPECT_NEAR(ey.stddev(), std::sqrt(cov[4]), 0.15 * std::sqrt(cov[4]));
  EXPECT_NEAR(et.stddev(), std::sqrt(cov[8]), 0.15 * std::sqrt(cov[8]));
}

TEST(Simulator, BatchedSteppingEqualsOneEnvAtATime) {
  const auto scene = room(5.0f, 5.0f);
  SimConfig config = small_config();
  config.ground_truth = true;
  config.camera.width = config.camera.height = 32;
  const motion::MotionModel model = motion::MotionModel::builtin("locobot");
  const Pose2 starts[3] = {{1.0, 1.0, 0.0}, {2.5, 2.5, 1.0}, {4.0, 1.0, 2.0}};
  Simulator batch(config, model, 3);
  std::vector<std::unique_ptr<Simulator>> singles;
  for (int i = 0; i < 3; ++i) {
    batch.reset(i, episode(scene, starts[i], 99 + i, i));
    singles.push_back(std::make_unique<Simulator>(config, model, 1));
    singles.back()->reset(0, episode(scene, starts[i], 99 + i, i));
  }
  Rng pick = make_rng(5);
  for (int k = 0; k < 60; ++k) {
    std::vector<Action> actions(3);
    for (auto& a : actions) a = static_cast<Action>(pick() % 3);
    batch.step(actions);
    for (int i = 0; i < 3; ++i) {
      singles[i]->step(std::vector<Action>{actions[i]});
      const EnvState& b = batch.state(i);
      const EnvState& s = singles[i]->state(0);
      ASSERT_EQ(b.T_world_agent.x, s.T_world_agent.x);
      ASSERT_EQ(b.T_world_agent.theta, s.T_world_agent.theta);
      ASSERT_EQ(b.T_world_odom.y, s.T_world_odom.y);
      ASSERT_EQ(batch.result(i).collided, singles[i]->result(0).collided);
      ASSERT_EQ(batch.result(i).covered_m2, singles[i]->result(0).covered_m2);
      ASSERT_EQ(0, std::memcmp(batch.frames().rgb(i).data(), singles[i]->frames().rgb(0).data(),
                               batch.frames().rgb(i).size()));
    }
  }
}

TEST(Simulator, DoneAtTheStepLimitOrStop) {
  const auto scene = room(4.0f, 4.0f);
  SimConfig config = small_config();
  config.max_steps = 5;
  Simulator sim(config, motion::MotionModel::builtin("locobot"), 2);
  sim.reset(0, episode(scene, {2.0, 2.0, 0.0}, 1));
  sim.reset(1, episode(scene, {2.0, 2.0, 0.0}, 2));
  sim.step(std::vector<Action>{Action::TurnLeft, Action::Stop});
  EXPECT_FALSE(sim.result(0).done);
  EXPECT_TRUE(sim.result(1).done);
  for (int k = 0; k < 4; ++k) sim.step(std::vector<Action>{Action::TurnLeft, Action::Forward});
  EXPECT_TRUE(sim.result(0).done);
  EXPECT_EQ(sim.result(0).step, 5);
  EXPECT_EQ(sim.result(1).step, 1);  // done envs ignore their actions
}

TEST(Simulator, RejectsBadInput) {
  const auto scene = room(4.0f, 4.0f);
  Simulator sim(small_config(), motion::MotionModel::builtin("locobot"), 1);
  EXPECT_THROW(sim.step(std::vector<Action>{Action::Forward}), ans::Error);  // never reset
  EXPECT_THROW(sim.reset(0, episode(scene, {-3.0, 2.0, 0.0}, 1)), ans::Error);  // outside the room
  EXPECT_THROW(sim.reset(0, episode(scene, {2.0, 0.02, 0.0}, 1)), ans::Error);  // inside the wall's margin
  EXPECT_THROW(sim.reset(0, EpisodeSpec{}), ans::Error);  // no scene
  sim.reset(0, episode(scene, {2.0, 2.0, 0.0}, 1));
  EXPECT_THROW(sim.step_codes(std::vector<int>{7}), ans::Error);
  EXPECT_THROW(sim.step_codes(std::vector<int>{-1}), ans::Error);
  EXPECT_THROW(sim.step(std::vector<Action>{static_cast<Action>(9)}), ans::Error);
  EXPECT_THROW(sim.step(std::vector<Action>{Action::Forward, Action::Forward}), ans::Error);
  EXPECT_EQ(sim.result(0).step, 0);  // nothing moved
  SimConfig bad = small_config();
  bad.max_steps = 0;
  EXPECT_THROW(Simulator(bad, motion::MotionModel::builtin("locobot"), 1), ans::Error);
}

TEST(SceneModel, AMeshWithoutAFloorIsAnError) {
  scene::Mesh m;
  m.source = "test:wall_only";
  const int wall = testing::add_material(m, "wall", {1, 1, 1});
  testing::add_quad(m, {0, 0, 0}, {2, 0, 0}, {0, 0, 2}, wall);  // vertical
  EXPECT_THROW(SceneModel::build(m), ans::Error);
}

TEST(SceneModel, FloorMaterialUnderEachCell) {
  const auto scene = room(4.0f, 4.0f);
  EXPECT_EQ(scene->floor_material_name(1.0, 2.0), "floor_wood");
  EXPECT_EQ(scene->floor_material_name(3.0, 2.0), "floor_carpet");
  EXPECT_EQ(scene->floor_material_name(-5.0, 2.0), "");
  EXPECT_NEAR(scene->floor_z(), 0.0, 0.05);
}

// Spinning once in the middle of a 4 x 4 m room: the camera (1.25 m up, 90 deg FOV) sees the floor from 1.25 m out,
// and the walls are within 3.2 m, so the covered area is the explorable square minus a disk of radius ~1.25 m.
TEST(Simulator, CoverageOfASpinMatchesTheAnalyticArea) {
  const auto scene = room(4.0f, 4.0f);
  SimConfig config;
  config.noise_multiplier = 0.0;
  config.render_threads = 1;
  Simulator sim(config, motion::MotionModel::builtin("locobot"), 1);
  sim.reset(0, episode(scene, {2.0, 2.0, 0.0}, 1));
  const double explorable = sim.state(0).region.area_m2;
  EXPECT_NEAR(explorable, 3.8 * 3.8, 15.2 * 0.05);  // (4 - 2 r)^2 within a one-cell ring
  for (int k = 0; k < 36; ++k) sim.step(std::vector<Action>{Action::TurnLeft});
  const double expected = 3.8 * 3.8 - kPi * 1.25 * 1.25;
  EXPECT_NEAR(sim.result(0).covered_m2, expected, 2 * kPi * 1.25 * 0.1 + 15.2 * 0.05);
  EXPECT_NEAR(sim.result(0).coverage_ratio, expected / explorable, 0.08);
}

}  // namespace
}  // namespace ans::sim
