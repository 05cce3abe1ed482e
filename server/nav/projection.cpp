#include "server/nav/projection.h"

#include <algorithm>
#include <cmath>

#include "common/error.h"

namespace ans::nav {

void ProjectionConfig::validate() const {
  require(width > 0 && height > 0, "projection: image size must be positive");
  require(hfov_deg > 0.0 && hfov_deg < 180.0, "projection: hfov_deg must be in (0, 180)");
  require(cell_m > 0.0, "projection: cell_m must be > 0");
  require(vision_range > 0 && vision_range % 2 == 0, "projection: vision_range must be a positive even number");
  require(obstacle_max_m > obstacle_min_m, "projection: need obstacle_min_m < obstacle_max_m");
  require(max_depth_m > 0.0, "projection: max_depth_m must be > 0");
}

double ProjectionConfig::focal_px() const { return width / (2.0 * std::tan(deg2rad(hfov_deg) / 2.0)); }

DepthProjector::DepthProjector(const ProjectionConfig& config) : cfg_(config) {
  cfg_.validate();
  const double f = cfg_.focal_px();
  left_per_depth_.resize(static_cast<size_t>(cfg_.width));
  up_per_depth_.resize(static_cast<size_t>(cfg_.height));
  for (int c = 0; c < cfg_.width; ++c) left_per_depth_[c] = -(c + 0.5 - cfg_.width / 2.0) / f;
  for (int r = 0; r < cfg_.height; ++r) up_per_depth_[r] = -(r + 0.5 - cfg_.height / 2.0) / f;
}

void DepthProjector::project(std::span<const float> depth, std::span<float> out) const {
  const int V = cfg_.vision_range;
  if (depth.size() != static_cast<size_t>(cfg_.width) * cfg_.height)
    throw Error("projection: depth buffer has " + std::to_string(depth.size()) + " values, expected " +
                std::to_string(cfg_.width * cfg_.height));
  if (out.size() != 2 * static_cast<size_t>(V) * V)
    throw Error("projection: output has " + std::to_string(out.size()) + " values, expected 2 x " +
                std::to_string(V) + " x " + std::to_string(V));
  std::fill(out.begin(), out.end(), 0.0f);
  float* obstacle = out.data();
  float* explored = out.data() + static_cast<size_t>(V) * V;
  const double inv_cell = 1.0 / cfg_.cell_m;
  const double max_depth = std::min(cfg_.max_depth_m, V * cfg_.cell_m);
  for (int r = 0; r < cfg_.height; ++r) {
    const float* row = depth.data() + static_cast<size_t>(r) * cfg_.width;
    const double up_k = up_per_depth_[r];
    for (int c = 0; c < cfg_.width; ++c) {
      const double d = row[c];
      if (!(d > 0.0) || d > max_depth) continue;  // no hit, NaN, or beyond the vision range
      const int i = V - 1 - static_cast<int>(std::floor(d * inv_cell));
      const int j = static_cast<int>(std::floor(-left_per_depth_[c] * d * inv_cell)) + V / 2;
      if (i < 0 || j < 0 || j >= V) continue;
      const size_t k = static_cast<size_t>(i) * V + j;
      explored[k] = 1.0f;
      const double up = cfg_.camera_height_m + up_k * d;
      if (up >= cfg_.obstacle_min_m && up <= cfg_.obstacle_max_m) obstacle[k] = 1.0f;
    }
  }
}

}  // namespace ans::nav
