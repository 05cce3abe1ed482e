#pragma once
// Placing an egocentric V x V patch (the projection.h convention: agent at the middle of the bottom edge, facing
// "up", cell (i, j) = forward [(V-1-i) c, (V-i) c), right [(j - V/2) c, (j - V/2 + 1) c)) into a top-down grid at a
// pose. Inverse mapping: every grid cell whose centre falls inside the rotated patch gets one sample, so a rotated
// patch leaves no holes.
#include <algorithm>
#include <cmath>

#include "common/geometry.h"
#include "server/nav/grid.h"

namespace ans::nav {

// Calls f(grid_index, u, v) for every grid cell whose centre lies in the patch placed at T_grid_agent (the agent's
// pose in the grid's world frame). (u, v) are continuous patch coordinates of the centre: row u in [0, V) (the
// cell row is floor(u)), column v in [0, V).
template <typename F>
void for_each_cell_under_patch(const GridSpec& grid, const Pose2& T_grid_agent, int V, double patch_cell_m, F&& f) {
  const double c = std::cos(T_grid_agent.theta), s = std::sin(T_grid_agent.theta);
  const double L = V * patch_cell_m, half = 0.5 * L;
  // Patch corners (forward, left) -> world, for the bounding box.
  double xmin = 1e300, xmax = -1e300, ymin = 1e300, ymax = -1e300;
  for (double fwd : {0.0, L}) {
    for (double left : {-half, half}) {
      const double x = T_grid_agent.x + c * fwd - s * left, y = T_grid_agent.y + s * fwd + c * left;
      xmin = std::min(xmin, x), xmax = std::max(xmax, x), ymin = std::min(ymin, y), ymax = std::max(ymax, y);
    }
  }
  const int ix0 = std::max(0, static_cast<int>(std::floor((xmin - grid.origin.x()) / grid.cell_m)));
  const int ix1 = std::min(grid.width - 1, static_cast<int>(std::floor((xmax - grid.origin.x()) / grid.cell_m)));
  const int iy0 = std::max(0, static_cast<int>(std::floor((ymin - grid.origin.y()) / grid.cell_m)));
  const int iy1 = std::min(grid.height - 1, static_cast<int>(std::floor((ymax - grid.origin.y()) / grid.cell_m)));
  const double inv = 1.0 / patch_cell_m;
  for (int iy = iy0; iy <= iy1; ++iy) {
    const double dy = grid.origin.y() + (iy + 0.5) * grid.cell_m - T_grid_agent.y;
    for (int ix = ix0; ix <= ix1; ++ix) {
      const double dx = grid.origin.x() + (ix + 0.5) * grid.cell_m - T_grid_agent.x;
      const double fwd = c * dx + s * dy, left = -s * dx + c * dy;
      const double u = V - fwd * inv, v = -left * inv + 0.5 * V;
      if (u >= 0.0 && u < V && v >= 0.0 && v < V) f(grid.index(ix, iy), u, v);
    }
  }
}

// Bilinear sample of one V x V patch channel at continuous patch coordinates (cell centres at +0.5), clamped.
inline float sample_patch_bilinear(const float* patch, int V, double u, double v) {
  const double fu = std::clamp(u - 0.5, 0.0, V - 1.0), fv = std::clamp(v - 0.5, 0.0, V - 1.0);
  const int i0 = std::min(static_cast<int>(fu), V - 2 < 0 ? 0 : V - 2);
  const int j0 = std::min(static_cast<int>(fv), V - 2 < 0 ? 0 : V - 2);
  const double a = fu - i0, b = fv - j0;
  const float* r0 = patch + static_cast<size_t>(i0) * V;
  const float* r1 = r0 + V;
  return static_cast<float>((1 - a) * ((1 - b) * r0[j0] + b * r0[j0 + 1]) + a * ((1 - b) * r1[j0] + b * r1[j0 + 1]));
}

inline float sample_patch_nearest(const float* patch, int V, double u, double v) {
  return patch[static_cast<size_t>(static_cast<int>(u)) * V + static_cast<int>(v)];
}

}  // namespace ans::nav
