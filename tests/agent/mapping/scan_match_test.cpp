// Scan-to-map matching on a hand-made projection: two walls at a right angle (every degree of freedom pinned) put
// in the map at the true pose, then the same scan matched from a prediction off by 6 cm, -4 cm and 2 degrees.
#include "agent/mapping/scan_match.h"

#include <gtest/gtest.h>

#include <cmath>

#include "agent/mapping/mapper.h"
#include "common/error.h"

namespace ans::mapping {
namespace {

constexpr int V = 64;

// Obstacle channel then explored channel (patch_placement.h layout: row 0 farthest, column V/2 straight ahead): a
// wall across at 2 m ahead and one along the left at 1 m, 3 cells thick (as a wall's projection is), the floor
// before them explored.
std::vector<float> corner_patch() {
  std::vector<float> p(2 * V * V, 0.0f);
  for (int i = 0; i < V; ++i)
    for (int j = 0; j < V; ++j) {
      const double fwd = (V - i - 0.5) * 0.05, left = (0.5 * V - j - 0.5) * 0.05;
      const bool wall = (std::abs(fwd - 2.0) < 0.075 && left > -1.0 && left < 1.075) ||
                        (std::abs(left - 1.0) < 0.075 && fwd > 0.3 && fwd < 2.075);
      p[static_cast<size_t>(i) * V + j] = wall ? 1.0f : 0.0f;
      p[V * V + static_cast<size_t>(i) * V + j] = fwd < 2.05 && left < 1.05 && left > -1.0 ? 1.0f : 0.0f;
    }
  return p;
}

TEST(ScanMatch, RecoversAPoseOffsetAgainstTheMap) {
  Mapper mapper;
  MapState state;
  mapper.reset(state);
  const std::vector<float> patch = corner_patch();
  const Pose2 T_true{0.3, -0.2, 0.4};
  mapper.aggregate(state, patch, T_true);
  ScanMatchConfig cfg;
  cfg.enabled = true;
  std::vector<float> scratch;
  // 6 cm, -4 cm and 2 degrees off (more than a step's odometry error): the map alone (no prior) puts it back within
  // 1 cm and 0.4 degree; the default prior (tuned on whole episodes, where per-step errors are smaller) settles
  // between the odometry and the map, nearer (measured: 4.1 cm, 1.5 degrees off).
  const Pose2 T_pred{T_true.x + 0.06, T_true.y - 0.04, T_true.theta + 2.0 * kPi / 180};
  const double d0 = std::hypot(0.06, 0.04), t0 = 2.0 * kPi / 180;
  for (const double prior : {0.0, cfg.prior_weight}) {
    ScanMatchConfig c = cfg;
    c.prior_weight = prior;
    const ScanMatchResult r = match_scan(state.obstacle, state.explored, std::span<const float>(patch).first(V * V),
                                         V, 0.05, T_pred, c, scratch);
    ASSERT_TRUE(r.matched);
    const double d = std::hypot(r.T_map_agent.x - T_true.x, r.T_map_agent.y - T_true.y);
    const double t = std::abs(r.T_map_agent.theta - T_true.theta);
    EXPECT_LT(d, prior == 0.0 ? 0.01 : 0.7 * d0) << "prior " << prior;
    EXPECT_LT(t, prior == 0.0 ? 0.4 * kPi / 180 : 0.85 * t0) << "prior " << prior;
    EXPECT_GT(r.score, r.score_at_prediction);
  }
  cfg = ScanMatchConfig{};
  // Matched at the true pose, it stays there.
  const ScanMatchResult same = match_scan(state.obstacle, state.explored, std::span<const float>(patch).first(V * V),
                                          V, 0.05, T_true, cfg, scratch);
  EXPECT_NEAR(same.T_map_agent.x, T_true.x, 1e-9);
  EXPECT_NEAR(same.T_map_agent.theta, T_true.theta, 1e-9);
}

TEST(ScanMatch, LeavesThePredictionWhereThereIsNothingToMatch) {
  Mapper mapper;
  MapState state;
  mapper.reset(state);
  const std::vector<float> patch = corner_patch();
  ScanMatchConfig cfg;
  std::vector<float> scratch;
  const Pose2 T_pred{1.0, 1.0, 0.2};
  // An empty map: the scan falls on unexplored cells.
  ScanMatchResult r = match_scan(state.obstacle, state.explored, std::span<const float>(patch).first(V * V), V, 0.05,
                                 T_pred, cfg, scratch);
  EXPECT_FALSE(r.matched);
  EXPECT_EQ(r.T_map_agent.x, T_pred.x);
  // A scan with a handful of obstacle cells.
  mapper.aggregate(state, patch, T_pred);
  std::vector<float> few(V * V, 0.0f);
  for (int j = 30; j < 35; ++j) few[static_cast<size_t>(20) * V + j] = 1.0f;
  r = match_scan(state.obstacle, state.explored, few, V, 0.05, T_pred, cfg, scratch);
  EXPECT_FALSE(r.matched);
  cfg.max_points = 0;
  EXPECT_THROW(cfg.validate(), Error);
}

}  // namespace
}  // namespace ans::mapping
