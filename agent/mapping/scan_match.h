#pragma once
// A classical pose correction for the depth mapper (`--pose-correction scan-match`): scan-to-map correlative
// matching (Olson, "Real-time correlative scan matching", ICRA 2009: an exhaustive search of a small window, then
// two refinements at half the steps).
// The odometry predicts the pose; every pose of a window around it (shifts and turns on a grid) places the depth
// projection's obstacle cells in the map, scores the map's obstacle values under them (bilinear), and pays a
// Gaussian prior for leaving the prediction; the best pose wins. The map anchors later scans to earlier ones, so
// drift grows only where there is little to match. A baseline beside the learned pose estimator (issue 16).
#include <span>
#include <vector>

#include "common/geometry.h"
#include "server/nav/grid.h"

namespace ans::mapping {

struct ScanMatchConfig {
  bool enabled = false;
  double max_shift_m = 0.10, shift_step_m = 0.025;  // the window: odometry error per step is a few cm
  double max_turn_deg = 4.0, turn_step_deg = 1.0;
  // Score units per sigma^2 of leaving the prediction: 0.05 chosen on the dev split (val seed 77, PointGoal) among
  // 0.02, 0.05, 0.1, 0.2 (docs/RESULTS.md "PointGoal"); 0 trusts the map alone.
  double prior_sigma_m = 0.05, prior_sigma_deg = 2.0, prior_weight = 0.05;
  int min_points = 30;            // obstacle cells in the scan, else no correction
  double min_known_share = 0.5;   // share of them on cells the map has explored, else no correction
  int max_points = 400;           // subsampled evenly above this
  void validate() const;
};

struct ScanMatchResult {
  Pose2 T_map_agent;   // the corrected pose (the prediction when not matched)
  bool matched = false;
  double score = 0, score_at_prediction = 0;  // mean obstacle value under the scan's points
};

// ego_obstacle: the V x V obstacle channel of an egocentric projection (server/nav/patch_placement.h layout),
// cells of patch_cell_m; map_obstacle / map_explored: the map before this scan is added. points: scratch.
ScanMatchResult match_scan(const nav::Grid<float>& map_obstacle, const nav::Grid<float>& map_explored,
                           std::span<const float> ego_obstacle, int V, double patch_cell_m, const Pose2& T_predicted,
                           const ScanMatchConfig& config, std::vector<float>& points);

}  // namespace ans::mapping
