#pragma once
// Coverage as the paper defines it: the explorable cells (navigable, connected to the start) that were seen, i.e.
// marked explored in the ground-truth egocentric projection (within 3.2 m, in the field of view) placed at the TRUE
// pose. Cov = covered area (m2), %Cov = Cov / explorable area. Per-environment state, passed explicitly; update()
// allocates nothing, reset() only when the scene grid size changes.
#include <cstdint>
#include <span>

#include "common/geometry.h"
#include "server/nav/top_down.h"

namespace ans::nav {

struct CoverageState {
  Grid<uint8_t> seen;            // over the scene grid: 1 = inside some explored patch cell
  int32_t component = -1;        // the explorable component of this episode
  int64_t covered_cells = 0;     // seen AND explorable
  int64_t explorable_cells = 0;
  double cell_area_m2 = 0.0;

  double covered_m2() const { return static_cast<double>(covered_cells) * cell_area_m2; }
  double explorable_m2() const { return static_cast<double>(explorable_cells) * cell_area_m2; }
  double covered_fraction() const {
    return explorable_cells > 0 ? static_cast<double>(covered_cells) / explorable_cells : 0.0;
  }
};

// Starts an episode at start_xy (throws ans::Error when it is not on the navigable area).
void reset_coverage(CoverageState& state, const SceneMaps& maps, const Eigen::Vector2d& start_xy);

// Marks the scene cells whose centre falls in an explored patch cell (value > threshold) of the V x V explored
// channel placed at T_world_agent. Returns the newly covered area in m2 (the paper's exploration reward is 0.02 x it).
double update_coverage(CoverageState& state, const SceneMaps& maps, std::span<const float> explored_patch, int V,
                       double patch_cell_m, const Pose2& T_world_agent, float threshold = 0.5f);

}  // namespace ans::nav
