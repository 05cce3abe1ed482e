#pragma once
// Ground-truth egocentric projection of a depth image (the Neural SLAM mapper's supervision target), as the
// reference: depth -> point cloud (pinhole, f = W / (2 tan(hfov/2))) -> height above the floor -> 2 x V x V patch.
//
// Depth: z-depth in metres along the optical axis, 0 = no hit, row 0 = top, col 0 = left, row-major H x W. The camera
// sits camera_height_m above the floor at the agent's xy, looks along the agent's +x (agent frame: x forward,
// y left, z up), no tilt. Pixel (r, c) at its centre has u = c + 0.5 - W/2, v = r + 0.5 - H/2 and sees the point
//   forward = d,  left = -u d / f,  up = camera_height_m - v d / f   (up is the height above the floor).
//
// Patch (V = vision_range cells of cell_m; 64 x 5 cm = 3.2 m): channel 0 obstacle, channel 1 explored, each V x V
// row-major, out[ch * V * V + i * V + j]. The agent stands at the middle of the bottom edge, facing "up":
//   cell (i, j) covers forward in [(V-1-i) cell_m, (V-i) cell_m) and right (= -left) in [(j - V/2) cell_m,
//   (j - V/2 + 1) cell_m). Row 0 is the farthest, row V-1 touches the agent; column V/2 is just right of it.
// A cell is 1 when at least one point falls in it: explored for any point, obstacle for a point with
// up in [obstacle_min_m, obstacle_max_m]; else 0. Depth beyond max_depth_m (3.2 m) and 0-depth pixels are ignored.
#include <span>
#include <vector>

#include "common/geometry.h"

namespace ans::nav {

struct ProjectionConfig {
  int width = 128, height = 128;  // depth image size
  double hfov_deg = 90.0;
  double camera_height_m = 1.25;
  double cell_m = 0.05;
  int vision_range = 64;          // patch side in cells
  double obstacle_min_m = 0.25, obstacle_max_m = 1.5;
  double max_depth_m = 3.2;
  void validate() const;
  int patch_cells() const { return vision_range * vision_range; }
  double focal_px() const;
};

// Precomputes the per-pixel ray factors once; project() allocates nothing.
class DepthProjector {
 public:
  explicit DepthProjector(const ProjectionConfig& config);
  const ProjectionConfig& config() const { return cfg_; }
  // depth: width*height floats. out: 2 * V * V floats, overwritten. Throws ans::Error on wrong sizes.
  void project(std::span<const float> depth, std::span<float> out) const;

 private:
  ProjectionConfig cfg_;
  std::vector<double> left_per_depth_;  // per column: -u / f
  std::vector<double> up_per_depth_;    // per row: -v / f
};

// The true pose change between consecutive poses, in the previous pose's frame (the pose estimator's target):
// T_world_curr = T_world_prev * result.
inline Pose2 true_pose_change(const Pose2& T_world_prev, const Pose2& T_world_curr) {
  return T_world_prev.between(T_world_curr);
}

}  // namespace ans::nav
