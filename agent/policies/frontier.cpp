#include "agent/policies/frontier.h"

#include <cmath>
#include <string>

#include "common/error.h"

namespace ans::policies {

void FrontierConfig::validate() const {
  require(obstacle_threshold > 0.0f && obstacle_threshold < 1.0f, "frontier: obstacle_threshold must be in (0, 1)");
  require(explored_threshold > 0.0f && explored_threshold < 1.0f, "frontier: explored_threshold must be in (0, 1)");
  require(min_cluster_cells >= 1, "frontier: min_cluster_cells must be >= 1");
  require(min_goal_distance_m >= 0.0, "frontier: min_goal_distance_m must be >= 0");
  require(reach_cells >= 0 && reach_cells <= 20, "frontier: reach_cells must be in [0, 20]");
}

FrontierFinder::FrontierFinder(FrontierConfig config) : config_(config) { config_.validate(); }

const std::vector<FrontierCluster>& FrontierFinder::find(const nav::Grid<float>& obstacle,
                                                          const nav::Grid<float>& explored,
                                                          std::span<const float> distance_m,
                                                          std::span<const uint8_t> excluded) {
  const nav::GridSpec& s = obstacle.spec;
  require(explored.width() == s.width && explored.height() == s.height,
          "frontier: the explored map is " + std::to_string(explored.width()) + "x" +
              std::to_string(explored.height()) + ", the obstacle map " + std::to_string(s.width) + "x" +
              std::to_string(s.height));
  require(distance_m.empty() || distance_m.size() == static_cast<size_t>(s.size()),
          "frontier: the distance field does not match the map size");
  require(excluded.empty() || excluded.size() == static_cast<size_t>(s.size()),
          "frontier: the excluded mask does not match the map size");
  const int w = s.width, h = s.height;
  const size_t n = static_cast<size_t>(s.size());
  frontier_.assign(n, 0);
  labels_.assign(n, 0);
  queue_.resize(n);
  clusters_.clear();

  const float min_goal = static_cast<float>(config_.min_goal_distance_m);
  const float ot = config_.obstacle_threshold, et = config_.explored_threshold;
  auto is_explored = [&](int i) { return explored.data[static_cast<size_t>(i)] > et; };
  for (int iy = 0; iy < h; ++iy)
    for (int ix = 0; ix < w; ++ix) {
      const int i = iy * w + ix;
      if (!is_explored(i) || obstacle.data[static_cast<size_t>(i)] > ot) continue;
      if (!excluded.empty() && excluded[static_cast<size_t>(i)]) continue;
      // Cells on the map border have no unexplored side we could go and look at.
      const bool next_to_unknown = (ix > 0 && !is_explored(i - 1)) || (ix + 1 < w && !is_explored(i + 1)) ||
                                   (iy > 0 && !is_explored(i - w)) || (iy + 1 < h && !is_explored(i + w));
      frontier_[static_cast<size_t>(i)] = next_to_unknown ? 1 : 0;
    }

  // 8-connected clusters by breadth-first search over the preallocated queue.
  for (int seed = 0; seed < static_cast<int>(n); ++seed) {
    if (!frontier_[static_cast<size_t>(seed)] || labels_[static_cast<size_t>(seed)]) continue;
    FrontierCluster c;
    const int32_t label = static_cast<int32_t>(clusters_.size()) + 1;
    size_t head = 0, tail = 0;
    queue_[tail++] = seed;
    labels_[static_cast<size_t>(seed)] = label;
    double sx = 0.0, sy = 0.0;
    while (head < tail) {
      const int i = queue_[head++];
      const int ix = i % w, iy = i / w;
      ++c.cells;
      sx += ix;
      sy += iy;
      if (!distance_m.empty()) {
        // The frontier cell itself when reachable, else the reachable cell next to it nearest to the agent.
        float d = distance_m[static_cast<size_t>(i)];
        Eigen::Vector2i at(ix, iy);
        const int r = d < std::numeric_limits<float>::infinity() ? 0 : config_.reach_cells;
        for (int dy = -r; dy <= r; ++dy)
          for (int dx = -r; dx <= r; ++dx) {
            const int jx = ix + dx, jy = iy + dy;
            if (jx < 0 || jy < 0 || jx >= w || jy >= h || dx * dx + dy * dy > r * r) continue;
            const float dj = distance_m[static_cast<size_t>(jy * w + jx)];
            if (dj < d) d = dj, at = {jx, jy};
          }
        if (d < c.distance_m) {
          c.distance_m = d;
          c.closest = at;
        }
        if (d >= min_goal && d < c.distance_far_m) {
          c.distance_far_m = d;
          c.closest_far = at;
        }
      }
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const int jx = ix + dx, jy = iy + dy;
          if ((dx == 0 && dy == 0) || jx < 0 || jy < 0 || jx >= w || jy >= h) continue;
          const int j = jy * w + jx;
          if (frontier_[static_cast<size_t>(j)] && !labels_[static_cast<size_t>(j)]) {
            labels_[static_cast<size_t>(j)] = label;
            queue_[tail++] = j;
          }
        }
    }
    c.centroid = {sx / c.cells, sy / c.cells};
    clusters_.push_back(c);
  }
  return clusters_;
}

bool FrontierFinder::closest(Eigen::Vector2i& cell, float& distance_m) const {
  // The nearest frontier cell at least min_goal_distance_m away; if every frontier is nearer, the nearest one.
  const FrontierCluster* far = nullptr;
  const FrontierCluster* near = nullptr;
  for (const FrontierCluster& c : clusters_) {
    if (c.cells < config_.min_cluster_cells) continue;
    if (std::isfinite(c.distance_far_m) && (!far || c.distance_far_m < far->distance_far_m)) far = &c;
    if (std::isfinite(c.distance_m) && (!near || c.distance_m < near->distance_m)) near = &c;
  }
  if (far) {
    cell = far->closest_far;
    distance_m = far->distance_far_m;
    return true;
  }
  if (near) {
    cell = near->closest;
    distance_m = near->distance_m;
    return true;
  }
  return false;
}

}  // namespace ans::policies
