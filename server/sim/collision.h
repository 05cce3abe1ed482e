#pragma once
// Collision with sliding for the robot base on the navigable grid, in the spirit of habitat's navmesh sliding.
// The navigable grid is the robot centre's free space (obstacles already dilated by the robot radius), so the robot
// is a point here. The free space is the zero superlevel set of a signed distance field of the grid (bilinear between
// cell centres), a smooth version of the cells, so walls at any angle slide instead of catching on the 5 cm
// staircase. A move is cut into short substeps; a substep that would leave the free space is projected back onto
// the boundary along its normal, which keeps the tangential component. collided = moved less than intended.
#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "server/nav/grid.h"

namespace ans::sim {

struct SlideResult {
  Eigen::Vector2d position;  // where the robot ends up (free() holds if it held at the start)
  bool collided = false;     // moved less than intended (habitat's rule: squared distance short by > 1e-5 m2)
};

class CollisionMap {
 public:
  CollisionMap() = default;
  // navigable: nonzero = the robot centre may be there. Builds the signed distance field once (a few ms).
  explicit CollisionMap(const nav::Grid<uint8_t>& navigable, double substep_m = 0.01);

  // The cell containing (x, y) is navigable.
  bool navigable(double x, double y) const;
  // (x, y) is inside the smooth free space the robot slides in: signed distance >= 0. This differs from
  // navigable() only within a fraction of a cell at rasterised corners (< 1.5 cm at 5 cm cells).
  bool free(double x, double y) const;
  // Signed distance to the navigable boundary (metres, > 0 inside), bilinear between cell centres.
  double signed_distance(double x, double y) const;
  // Unit normal of the boundary pointing into the navigable area (gradient of the signed distance field).
  Eigen::Vector2d normal(double x, double y) const;
  // Moves from `from` by `displacement` (world metres), sliding along the navigable boundary. Allocation-free.
  SlideResult slide(const Eigen::Vector2d& from, const Eigen::Vector2d& displacement) const;

  const nav::GridSpec& spec() const { return spec_; }
  const nav::Grid<uint8_t>& navigable_grid() const { return navigable_; }

 private:
  double sdf_at_cell(int ix, int iy) const;
  // Contact projects this far inside, so a robot at an axis-aligned wall stays in the navigable cell.
  static constexpr double kContactMarginM = 1e-3;

  nav::GridSpec spec_;
  nav::Grid<uint8_t> navigable_;
  std::vector<float> sdf_m_;  // per cell centre, metres
  double substep_m_ = 0.01;
};

}  // namespace ans::sim
