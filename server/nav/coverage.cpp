#include "server/nav/coverage.h"

#include <algorithm>

#include "common/error.h"
#include "server/nav/patch_placement.h"

namespace ans::nav {

void reset_coverage(CoverageState& s, const SceneMaps& maps, const Eigen::Vector2d& start_xy) {
  const ExplorableRegion r = maps.explorable(start_xy);
  if (s.seen.data.size() != static_cast<size_t>(maps.spec.size())) {
    s.seen = Grid<uint8_t>(maps.spec, 0);
  } else {
    s.seen.spec = maps.spec;
    std::fill(s.seen.data.begin(), s.seen.data.end(), uint8_t{0});
  }
  s.component = r.component;
  s.covered_cells = 0;
  s.explorable_cells = r.cells;
  s.cell_area_m2 = maps.spec.cell_area_m2();
}

double update_coverage(CoverageState& s, const SceneMaps& maps, std::span<const float> explored_patch, int V,
                       double patch_cell_m, const Pose2& T_world_agent, float threshold) {
  require(explored_patch.size() == static_cast<size_t>(V) * V, "coverage: explored patch must have V x V values");
  require(s.component >= 0 && s.seen.data.size() == static_cast<size_t>(maps.spec.size()),
          "coverage: update before reset (or for another scene)");
  const int64_t before = s.covered_cells;
  const float* patch = explored_patch.data();
  const int32_t* comp = maps.component.data.data();
  uint8_t* seen = s.seen.data.data();
  for_each_cell_under_patch(maps.spec, T_world_agent, V, patch_cell_m, [&](int64_t k, double u, double v) {
    if (seen[k] || !(sample_patch_nearest(patch, V, u, v) > threshold)) return;
    seen[k] = 1;
    if (comp[k] == s.component) ++s.covered_cells;
  });
  return static_cast<double>(s.covered_cells - before) * s.cell_area_m2;
}

}  // namespace ans::nav
