// The ground-truth expert on hand-made egocentric projections (no networks, milliseconds).
#include "agent/learned/expert.h"

#include <gtest/gtest.h>

#include <cmath>

#include "common/error.h"
#include "server/service/observation_codec.h"

namespace ans::learned {
namespace {

constexpr int V = 64;
constexpr double kCell = 0.05;

mapping::MapperConfig map_config() {
  mapping::MapperConfig m;
  m.map_size = 128;  // 6.4 m
  return m;
}

// A 2 x V x V projection (projection.h layout: row 0 farthest, column V/2 just right of the agent): everything
// explored, obstacles where wall(forward_m, right_m) says so; bit packed as the supervision carries it.
template <class Wall>
std::vector<std::uint8_t> projection(Wall wall) {
  std::vector<float> cells(2 * V * V, 0.0f);
  for (int i = 0; i < V; ++i)
    for (int j = 0; j < V; ++j) {
      const double forward = (V - 1 - i + 0.5) * kCell, right = (j - V / 2 + 0.5) * kCell;
      cells[i * V + j] = wall(forward, right) ? 1.0f : 0.0f;
      cells[V * V + i * V + j] = 1.0f;
    }
  std::vector<std::uint8_t> bits(2 * V * V / 8);
  service::codec::pack_bits(cells, bits);
  return bits;
}

TEST(GroundTruthExpert, GoesStraightOnFreeGroundAndAroundATrueWall) {
  const Pose2 T_world_map{2.0, -1.0, 0.5};
  const Pose2 T_world_agent = T_world_map;  // the start: the map origin, facing the map's +x
  const Eigen::Vector2d goal(0.25, 0.0);    // a short-term goal straight ahead (the predicted plan says forward)
  GroundTruthExpert free(map_config(), {}), walled(map_config(), {});
  free.observe(0, 0, projection([](double, double) { return false; }), T_world_map, T_world_agent,
               motion::Action::TurnLeft);
  EXPECT_EQ(free.action(goal), 0);
  // A true wall 0.15-0.2 m ahead, from 1 m on the left to 0.3 m on the right: the way around is on the right.
  walled.observe(0, 0, projection([](double f, double r) { return f >= 0.15 && f < 0.2 && r > -1.0 && r < 0.3; }),
                 T_world_map, T_world_agent, motion::Action::TurnLeft);
  EXPECT_NEAR(walled.T_map_true().x, 0.0, 1e-12);
  EXPECT_GT(walled.map().obstacle.at(67, 64), 0.5f);  // (0.17 m, 0.02 m) in the map frame
  EXPECT_EQ(walled.action(goal), 2);
  // Facing almost backwards (3 rad left of +x), the goal is 3 rad to the right: turn right, not forward.
  walled.reset();
  walled.observe(0, 0, projection([](double, double) { return false; }), T_world_map,
                 T_world_map * Pose2{0.0, 0.0, 3.0}, motion::Action::TurnLeft);
  EXPECT_EQ(walled.action(goal), 2);
}

TEST(GroundTruthExpert, TurnsAtTheGoalAndIsInvalidWithoutSupervision) {
  GroundTruthExpert e(map_config(), {});
  EXPECT_EQ(e.action({0.25, 0.0}), -1);  // nothing observed yet
  const Pose2 T_world_map{1.0, 1.0, 0.0};
  e.observe(0, 0, projection([](double, double) { return false; }), T_world_map, T_world_map * Pose2{0.5, 0.5, 0.0},
            motion::Action::TurnLeft);
  EXPECT_NEAR(e.T_map_true().x, 0.5, 1e-12);
  EXPECT_EQ(e.action({0.5, 0.5}), 1);  // at the goal: a turn, not a Stop
  e.invalidate();
  EXPECT_EQ(e.action({1.0, 0.5}), -1);
  EXPECT_THROW(e.observe(3, 0, std::vector<std::uint8_t>(10), T_world_map, T_world_map, motion::Action::TurnLeft),
               Error);
}

TEST(GroundTruthExpert, MarksCollisionsFromTheTrueMotion) {
  GroundTruthExpert e(map_config(), {});
  const auto empty = projection([](double, double) { return false; });
  const Pose2 T_world_map{};
  e.observe(0, 0, empty, T_world_map, T_world_map, motion::Action::TurnLeft);
  EXPECT_EQ(e.action({0.25, 0.0}), 0);
  // A forward step that did not move (truly): collision cells ahead; the way ahead is now blocked.
  for (int step = 1; step <= 3; ++step) e.observe(0, step, empty, T_world_map, T_world_map, motion::Action::Forward);
  EXPECT_NE(e.action({0.25, 0.0}), 0);
}

}  // namespace
}  // namespace ans::learned
