#include "agent/planning/planner.h"

#include <gtest/gtest.h>

#include <cmath>

#include "common/error.h"

namespace ans::planning {
namespace {

nav::GridSpec map_spec(int n) {
  nav::GridSpec s;
  s.width = s.height = n;
  s.origin = Eigen::Vector2d::Constant(-0.5 * n * s.cell_m);
  return s;
}

struct World {
  nav::GridSpec spec = map_spec(120);  // 6 m x 6 m, centred
  std::vector<float> obstacle = std::vector<float>(static_cast<size_t>(spec.size()), 0.0f);
  void wall(double x0, double y0, double x1, double y1) {
    for (int iy = 0; iy < spec.height; ++iy)
      for (int ix = 0; ix < spec.width; ++ix) {
        const auto c = spec.center_of(ix, iy);
        if (c.x() >= x0 && c.x() <= x1 && c.y() >= y0 && c.y() <= y1) obstacle[spec.index(ix, iy)] = 1.0f;
      }
  }
  bool hits(const Eigen::Vector2d& a, const Eigen::Vector2d& b) const {
    for (int k = 0; k <= 20; ++k) {
      const Eigen::Vector2d p = a + (b - a) * (k / 20.0);
      const auto c = spec.cell_of(p.x(), p.y());
      if (obstacle[spec.index(c.x(), c.y())] > 0.5f) return true;
    }
    return false;
  }
};

// Follows short-term goals with perfect motion; returns the path length, or -1 if the goal was not reached.
double follow(const Planner& planner, PlannerState& st, const World& w, Pose2 pose, const Eigen::Vector2d& goal) {
  double length = 0;
  for (int step = 0; step < 200; ++step) {
    const PlanResult r = planner.plan(st, w.obstacle, pose, goal);
    if (r.goal_reached && (r.goal_used - goal).norm() < 1e-9) return length + (goal - Eigen::Vector2d(pose.x, pose.y)).norm();
    EXPECT_FALSE(w.hits({pose.x, pose.y}, r.short_term_goal)) << "step " << step;
    EXPECT_LE(r.distance_m, planner.config().step_m + 1e-9);
    EXPECT_GT(r.distance_m, 0.0);
    length += r.distance_m;
    pose = {r.short_term_goal.x(), r.short_term_goal.y(), pose.theta + deg2rad(r.angle_deg)};
  }
  return -1;
}

TEST(Planner, OpenSpaceGoesStraightToTheGoal) {
  World w;
  const Planner planner;
  PlannerState st;
  planner.reset(st, w.spec);
  const PlanResult r = planner.plan(st, w.obstacle, {-2.0, 0.0, 0.0}, {2.0, 0.0});
  EXPECT_TRUE(r.goal_reachable);
  EXPECT_NEAR(r.distance_m, 0.25, 0.03);
  EXPECT_NEAR(r.angle_deg, 0.0, 8.0);  // short-term goals are cell centres
  EXPECT_NEAR(r.goal_distance_m, 4.0, 0.1);
  EXPECT_EQ(deterministic_action(r, planner.config()), LocalAction::Forward);
  const PlanResult back = planner.plan(st, w.obstacle, {-2.0, 0.0, kPi}, {2.0, 0.0});
  EXPECT_GT(std::abs(back.angle_deg), 170.0);
  EXPECT_NE(deterministic_action(back, planner.config()), LocalAction::Forward);
  const PlanResult left = planner.plan(st, w.obstacle, {0.0, 0.0, 0.0}, {0.0, 2.0});
  EXPECT_EQ(deterministic_action(left, planner.config()), LocalAction::TurnLeft);
  const PlanResult there = planner.plan(st, w.obstacle, {1.9, 0.05, 0.0}, {2.0, 0.0});
  EXPECT_TRUE(there.goal_reached);
  EXPECT_EQ(deterministic_action(there, planner.config()), LocalAction::Stop);
}

TEST(Planner, PathAvoidsAWallAndReachesTheGoal) {
  World w;
  w.wall(-0.05, -3.0, 0.05, 1.0);  // a wall at x = 0 from the bottom edge up to y = 1
  const Planner planner;
  PlannerState st;
  planner.reset(st, w.spec);
  const Eigen::Vector2d start(-1.0, 0.0), goal(1.0, 0.0);
  const double length = follow(planner, st, w, {start.x(), start.y(), 0.0}, goal);
  ASSERT_GT(length, 0.0) << "goal not reached";
  // Around the wall's end (0, 1) kept at the dilation radius: at least the straight detour via the corner.
  const double detour = 2.0 * std::hypot(1.0, 1.0 + 0.1);
  EXPECT_GT(length, detour - 0.1);
  EXPECT_LT(length, detour * 1.15);
}

TEST(Planner, UnreachableGoalFallsBackToTheNearestReachableCell) {
  World w;
  w.wall(1.0, -0.6, 2.2, -0.5);
  w.wall(1.0, 0.5, 2.2, 0.6);
  w.wall(1.0, -0.6, 1.1, 0.6);
  w.wall(2.1, -0.6, 2.2, 0.6);  // a closed box around (1.6, 0)
  const Planner planner;
  PlannerState st;
  planner.reset(st, w.spec);
  const PlanResult r = planner.plan(st, w.obstacle, {-1.0, 0.0, 0.0}, {1.6, 0.0});
  EXPECT_FALSE(r.goal_reachable);
  EXPECT_LT(r.goal_used.x(), 1.0);  // outside the box, on the agent's side
  EXPECT_NEAR(r.goal_used.y(), 0.0, 0.1);
  EXPECT_GT(r.goal_used.x(), 0.75);
  EXPECT_TRUE(std::isfinite(r.goal_distance_m));
  EXPECT_THROW(planner.plan(st, w.obstacle, {10.0, 0.0, 0.0}, {0.0, 0.0}), Error);
}

TEST(Planner, ACollisionMarksCellsAheadAndThePlanGoesAround) {
  World w;
  const Planner planner;
  PlannerState st;
  planner.reset(st, w.spec);
  const Pose2 pose{0.0, 0.025, 0.0};
  EXPECT_FALSE(planner.observe_motion(st, pose, {0.25, 0.025, 0.0}, true));
  EXPECT_FALSE(planner.observe_motion(st, pose, pose, false));  // turns never collide
  EXPECT_TRUE(planner.observe_motion(st, pose, pose, true));
  EXPECT_EQ(st.collision_width, 3);  // did not move at all: the block widens
  int marked = 0;
  for (uint8_t v : st.collision.data) marked += v;
  EXPECT_EQ(marked, 2 * 3);
  const auto ahead = st.collision.spec.cell_of(0.175, 0.025);
  EXPECT_EQ(st.collision.at(ahead.x(), ahead.y()), 1);
  const PlanResult r = planner.plan(st, w.obstacle, pose, {2.0, 0.025});
  EXPECT_GT(std::abs(r.angle_deg), 10.0);  // the straight line is blocked now
  for (int k = 0; k < 10; ++k) planner.observe_motion(st, pose, pose, true);
  EXPECT_TRUE(planner.plan(st, w.obstacle, pose, {2.0, 0.0}).stuck);
  EXPECT_EQ(st.collision_width, 9);
  planner.reset(st, w.spec);
  EXPECT_EQ(st.consecutive_collisions, 0);
}

// A doorway narrower than the dilated obstacles leave (4 cells free here; 0.1 m = 2 cells of dilation on each side
// closes it) keeps the goal behind the wall reachable: the plan is made again with half the dilation before the
// nearest reachable cell stands in for the goal (that cell was the wall just ahead, where agents pressed on).
TEST(Planner, AGapTheDilationClosesIsPlannedThroughWithHalfTheDilation) {
  World w;
  w.wall(1.0, -3.0, 1.1, -0.08);
  w.wall(1.0, 0.08, 1.1, 3.0);
  const Planner planner;
  PlannerState st;
  planner.reset(st, w.spec);
  const PlanResult r = planner.plan(st, w.obstacle, {0.0, 0.0, 0.0}, {2.0, 0.0});
  EXPECT_TRUE(r.goal_reachable);
  EXPECT_NEAR(r.goal_distance_m, 2.0, 0.15);
  EXPECT_NEAR(r.angle_deg, 0.0, 15.0);
  EXPECT_GT(follow(planner, st, w, {0.0, 0.0, 0.0}, {2.0, 0.0}), 0.0);
}

// Where the agent has been is free whatever the map says later (a smeared obstacle over the way back).
TEST(Planner, ThePathTakenStaysTraversable) {
  World w;
  const Planner planner;
  PlannerState st;
  planner.reset(st, w.spec);
  // The agent came along y = 0 from x = -1 to x = 0.
  for (int k = 0; k < 4; ++k)
    planner.observe_motion(st, {-1.0 + 0.25 * k, 0.0, 0.0}, {-0.75 + 0.25 * k, 0.0, 0.0}, true);
  // Now the map closes it in: a box of obstacles around it with no way out but where it came from, which the map
  // also (wrongly) shows as an obstacle.
  w.wall(-2.0, 0.3, 0.6, 0.4);
  w.wall(-2.0, -0.4, 0.6, -0.3);
  w.wall(0.5, -0.4, 0.6, 0.4);
  w.wall(-0.6, -0.3, -0.5, 0.3);
  const PlanResult r = planner.plan(st, w.obstacle, {0.0, 0.0, 0.0}, {-1.5, 1.5});
  EXPECT_TRUE(r.goal_reachable);
  EXPECT_GT(std::abs(r.angle_deg), 90.0);  // back the way it came
}

// A bump blocks the cells ahead even inside the clearance around the agent: pressed against the end of a dead-end
// corridor with the goal behind it (unreachable), the stand-in goal is not a cell ahead inside the clearance (where
// the agent pressed on) but a cell beside the bumped strip.
TEST(Planner, ABumpBlocksTheCellsAheadInsideTheClearance) {
  World w;
  w.wall(0.3, -3.0, 0.4, 3.0);  // a wall across the whole map, 0.3 m ahead
  w.wall(-3.0, 0.26, 0.34, 0.34);
  w.wall(-3.0, -0.34, 0.34, -0.26);  // the corridor's sides
  const Planner planner;
  PlannerState st;
  planner.reset(st, w.spec);
  const Pose2 pose{0.025, 0.025, 0.0};  // a cell centre
  for (int k = 0; k < 4; ++k) planner.observe_motion(st, pose, pose, true);
  const PlanResult r = planner.plan(st, w.obstacle, pose, {1.5, 0.025});
  EXPECT_FALSE(r.goal_reachable);
  const Eigen::Vector2d d = r.goal_used - Eigen::Vector2d(pose.x, pose.y);
  EXPECT_FALSE(d.x() > 0.05 + 1e-6 && std::abs(d.y()) < 0.1)
      << "stand-in goal straight ahead: " << r.goal_used.transpose();
}

}  // namespace
}  // namespace ans::planning
