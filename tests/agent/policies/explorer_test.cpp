#include "agent/policies/explorer.h"

#include <gtest/gtest.h>

#include "agent/policies/planner_policy.h"
#include "agent/policies/random_policy.h"
#include "common/error.h"
#include "tests/server/sim/test_scenes.h"

namespace ans::policies {
namespace {

ExploreConfig config(int steps, double noise = 1.0) {
  ExploreConfig c;
  c.sim.max_steps = steps;
  c.sim.noise_multiplier = noise;
  c.sim.render_threads = 2;
  c.mapper.map_size = 240;  // 12 m: enough for the test rooms
  c.threads = 2;
  return c;
}

sim::EpisodeSpec episode(std::shared_ptr<const sim::SceneModel> scene, Pose2 start, uint64_t seed) {
  sim::EpisodeSpec e;
  e.scene = std::move(scene);
  e.T_world_start = start;
  e.seed = seed;
  e.id = "ep" + std::to_string(seed);
  return e;
}

// The paper's FBE covers small scenes almost completely; a closed 5 x 4 m room must be > 95% covered in 1000 steps.
TEST(FbePolicy, CoversAClosedBoxRoom) {
  const auto scene = sim::SceneModel::build(sim::testing::box_room(5.0f, 4.0f));
  FbePolicy policy(1);
  Explorer explorer(config(1000), motion::MotionModel::builtin("locobot"), policy);
  const std::vector<sim::EpisodeSpec> eps{episode(scene, {1.0, 1.0, 0.3}, 3)};
  const auto records = explorer.run(eps);
  ASSERT_EQ(records.size(), 1u);
  const EpisodeRecord& r = records[0];
  EXPECT_EQ(r.steps, 1000);
  EXPECT_FALSE(r.stopped);
  EXPECT_GT(r.coverage_ratio(), 0.95) << "covered " << r.covered_m2() << " of " << r.explorable_m2 << " m2";
  EXPECT_GE(r.goals.size(), 2u);
  EXPECT_EQ(r.curve_steps.front(), 0);
  EXPECT_EQ(r.curve_steps.back(), 1000);
  EXPECT_EQ(r.curve_steps.size(), 41u);  // every 25 steps
  for (size_t k = 1; k < r.curve_m2.size(); ++k) EXPECT_GE(r.curve_m2[k], r.curve_m2[k - 1]);
}

TEST(RandomPolicy, RunsBatchedEpisodesAndIsReproducible) {
  const auto scene = sim::SceneModel::build(sim::testing::box_room(4.0f, 4.0f));
  std::vector<sim::EpisodeSpec> eps;
  for (uint64_t k = 0; k < 3; ++k) eps.push_back(episode(scene, {2.0, 2.0, 0.5 * k}, 10 + k));
  auto run = [&] {
    RandomPolicy policy(2);
    Explorer explorer(config(60), motion::MotionModel::builtin("locobot"), policy);
    return explorer.run(eps);
  };
  const auto a = run(), b = run();
  ASSERT_EQ(a.size(), 3u);
  for (size_t k = 0; k < 3; ++k) {
    EXPECT_EQ(a[k].episode_id, eps[k].id);
    EXPECT_EQ(a[k].steps, 60);
    EXPECT_EQ(a[k].true_trajectory.back().x, b[k].true_trajectory.back().x);
    EXPECT_EQ(a[k].covered_m2(), b[k].covered_m2());
  }
  EXPECT_NE(a[0].true_trajectory.back().x, a[1].true_trajectory.back().x);
}

// A wall with a gap between start and goal: the planner goes around and stops within 0.2 m.
TEST(PointGoalPolicy, ReachesAGoalBehindAWallAndStops) {
  scene::Mesh m = sim::testing::box_room(6.0f, 4.0f);
  const int wall = sim::testing::add_material(m, "wall_paint", {0.9f, 0.9f, 0.85f});
  sim::testing::add_box(m, {2.9f, 0.0f, 0.0f}, {3.1f, 3.0f, 2.5f}, wall);  // gap at y in [3, 4]
  const auto scene = sim::SceneModel::build(std::move(m));
  PointGoalPolicy policy(1);
  Explorer explorer(config(500, 0.0), motion::MotionModel::builtin("locobot"), policy);
  sim::EpisodeSpec e = episode(scene, {1.0, 1.0, 0.0}, 1);
  e.goal = Eigen::Vector2d(5.0, 1.0);
  const auto records = explorer.run(std::vector<sim::EpisodeSpec>{e});
  EXPECT_TRUE(records[0].stopped);
  EXPECT_LT(records[0].goal_distance_m, 0.2);
  double max_y = 0.0;
  for (const Pose2& p : records[0].true_trajectory) max_y = std::max(max_y, p.y);
  EXPECT_GT(max_y, 3.0);  // went through the gap
}

// The stop rule is the estimate inside stop_radius_m, not the success radius: with noise off (estimate = truth)
// the agent stops only inside whichever radius it is given, so a radius under the 0.2 m of success leaves a margin
// for the pose error of a noisy run. A radius well under the 0.25 m forward step is not always reached: on some
// approaches the agent steps over the disk and circles it (2 of these 12 goals at 0.1 m with the plain march, 4
// with the guided one, issue 31), so the 0.1 m case asks for most goals, not all.
TEST(PointGoalPolicy, StopsInsideItsStopRadius) {
  const auto scene = sim::SceneModel::build(sim::testing::box_room(6.0f, 4.0f));
  for (const double radius : {0.3, 0.1}) {
    int stopped = 0, goals = 0;
    for (const double gx : {4.5, 4.55, 4.6, 4.65})
      for (const double gy : {2.6, 2.7, 2.8}) {
        PointGoalConfig pc;
        pc.stop_radius_m = radius;
        PointGoalPolicy policy(1, pc);
        Explorer explorer(config(120, 0.0), motion::MotionModel::builtin("locobot"), policy);
        sim::EpisodeSpec e = episode(scene, {1.0, 1.0, 0.0}, 1);
        e.goal = Eigen::Vector2d(gx, gy);
        const auto records = explorer.run(std::vector<sim::EpisodeSpec>{e});
        ++goals;
        if (!records[0].stopped) continue;
        ++stopped;
        EXPECT_LE(records[0].goal_distance_m, radius + 1e-6) << "radius " << radius << " goal " << gx << ", " << gy;
      }
    if (radius > 0.25) {
      EXPECT_EQ(stopped, goals) << "radius " << radius;
    } else {
      EXPECT_GE(3 * stopped, 2 * goals) << "radius " << radius;
    }
  }
}

// The classical pose correction against the real simulator's LoCoBot noise: FBE in a furnished 7 x 5 m room,
// the same 4 episodes (starts, noise seeds) dead-reckoned and scan-matched. Where the agent thinks it ended drifts
// less with the scan matching.
TEST(ScanMatch, DriftsLessThanDeadReckoningOnTheSimulatorsNoise) {
  scene::Mesh mesh = sim::testing::box_room(7.0f, 5.0f);
  const int wood = sim::testing::add_material(mesh, "table", {0.6f, 0.4f, 0.2f});
  sim::testing::add_box(mesh, {1.5f, 1.0f, 0.0f}, {2.3f, 1.6f, 0.8f}, wood);
  sim::testing::add_box(mesh, {4.5f, 3.2f, 0.0f}, {5.5f, 3.8f, 1.0f}, wood);
  sim::testing::add_box(mesh, {3.2f, 0.2f, 0.0f}, {3.6f, 2.0f, 1.5f}, wood);
  const auto scene = sim::SceneModel::build(mesh);
  auto end_error = [&](bool scan_match) {
    ExploreConfig c = config(400);
    c.mapper.scan_match.enabled = scan_match;
    FbePolicy policy(2);
    Explorer explorer(c, motion::MotionModel::builtin("locobot"), policy);
    std::vector<sim::EpisodeSpec> eps;
    for (uint64_t k = 0; k < 4; ++k) eps.push_back(episode(scene, {1.0 + k, 2.5, 0.5 * k}, 11 + k));
    double sum = 0;
    for (const EpisodeRecord& r : explorer.run(eps)) {
      const Pose2 &t = r.true_trajectory.back(), &e = r.estimated_trajectory.back();
      sum += std::hypot(t.x - e.x, t.y - e.y);
    }
    return sum / 4;
  };
  const double odometry = end_error(false), matched = end_error(true);
  std::printf("end-of-episode pose error: odometry %.3f m, scan matching %.3f m\n", odometry, matched);
  EXPECT_GT(odometry, 0.05);  // the noise is on
  EXPECT_LT(matched, 0.7 * odometry);
}

TEST(Explorer, RejectsMoreEnvsThanEpisodesAndUnknownPolicies) {
  const auto scene = sim::SceneModel::build(sim::testing::box_room(4.0f, 4.0f));
  RandomPolicy policy(2);
  Explorer explorer(config(10), motion::MotionModel::builtin("locobot"), policy);
  EXPECT_THROW(explorer.run(std::vector<sim::EpisodeSpec>{episode(scene, {2.0, 2.0, 0.0}, 1)}), ans::Error);
  EXPECT_THROW(make_policy("greedy", 1), ans::Error);
}

}  // namespace
}  // namespace ans::policies
