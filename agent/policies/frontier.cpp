#include "agent/policies/frontier.h"

#include <algorithm>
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
  label(obstacle, explored, excluded);
  if (!distance_m.empty()) measure(distance_m);
  return clusters_;
}

void FrontierFinder::label(const nav::Grid<float>& obstacle, const nav::Grid<float>& explored,
                           std::span<const uint8_t> excluded) {
  const nav::GridSpec& s = obstacle.spec;
  require(explored.width() == s.width && explored.height() == s.height,
          "frontier: the explored map is " + std::to_string(explored.width()) + "x" +
              std::to_string(explored.height()) + ", the obstacle map " + std::to_string(s.width) + "x" +
              std::to_string(s.height));
  require(excluded.empty() || excluded.size() == static_cast<size_t>(s.size()),
          "frontier: the excluded mask does not match the map size");
  spec_ = s;
  const int w = s.width, h = s.height;
  const size_t n = static_cast<size_t>(s.size());
  frontier_.assign(n, 0);
  labels_.assign(n, 0);
  members_.clear();
  members_.reserve(n);  // a no-op after the first call on this map size (as candidates_)
  candidates_.reserve(n);
  clusters_.clear();
  cluster_begin_.clear();

  const float ot = config_.obstacle_threshold, et = config_.explored_threshold;
  auto is_explored = [&](int i) { return explored.data[static_cast<size_t>(i)] > et; };
  candidates_.clear();
  // Most of a map is unexplored: blocks of cells with no explored one are skipped by a compare the compiler
  // vectorises, so the scan costs what was explored.
  constexpr size_t kBlock = 32;
  for (size_t b = 0; b < n; b += kBlock) {
    const size_t end = std::min(n, b + kBlock);
    bool any = false;
    for (size_t k = b; k < end; ++k) any |= explored.data[k] > et;
    if (!any) continue;
    for (size_t k = b; k < end; ++k) {
      const int i = static_cast<int>(k);
      if (!is_explored(i) || obstacle.data[k] > ot) continue;
      if (!excluded.empty() && excluded[k]) continue;
      const int ix = i % w, iy = i / w;
      // Cells on the map border have no unexplored side we could go and look at.
      const bool next_to_unknown = (ix > 0 && !is_explored(i - 1)) || (ix + 1 < w && !is_explored(i + 1)) ||
                                   (iy > 0 && !is_explored(i - w)) || (iy + 1 < h && !is_explored(i + w));
      if (next_to_unknown) {
        frontier_[k] = 1;
        candidates_.push_back(i);
      }
    }
  }

  // 8-connected clusters by breadth-first search; members_ is the queue, so each cluster's cells stay together.
  for (const int seed : candidates_) {  // in index order, as a scan of the grid
    if (labels_[static_cast<size_t>(seed)]) continue;
    FrontierCluster c;
    const int32_t label = static_cast<int32_t>(clusters_.size()) + 1;
    size_t head = members_.size();
    cluster_begin_.push_back(head);
    members_.push_back(seed);
    labels_[static_cast<size_t>(seed)] = label;
    double sx = 0.0, sy = 0.0;
    while (head < members_.size()) {
      const int i = members_[head++];
      const int ix = i % w, iy = i / w;
      ++c.cells;
      sx += ix;
      sy += iy;
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const int jx = ix + dx, jy = iy + dy;
          if ((dx == 0 && dy == 0) || jx < 0 || jy < 0 || jx >= w || jy >= h) continue;
          const int j = jy * w + jx;
          if (frontier_[static_cast<size_t>(j)] && !labels_[static_cast<size_t>(j)]) {
            labels_[static_cast<size_t>(j)] = label;
            members_.push_back(j);
          }
        }
    }
    c.centroid = {sx / c.cells, sy / c.cells};
    clusters_.push_back(c);
  }
  cluster_begin_.push_back(members_.size());
}

void FrontierFinder::measure(std::span<const float> distance_m) {
  require(distance_m.size() == static_cast<size_t>(spec_.size()),
          "frontier: the distance field does not match the map size");
  const int w = spec_.width, h = spec_.height;
  const float min_goal = static_cast<float>(config_.min_goal_distance_m);
  for (size_t k = 0; k < clusters_.size(); ++k) {
    FrontierCluster& c = clusters_[k];
    c.closest = c.closest_far = {-1, -1};
    c.distance_m = c.distance_far_m = std::numeric_limits<float>::infinity();
    for (size_t m = cluster_begin_[k]; m < cluster_begin_[k + 1]; ++m) {
      const int i = members_[m];
      const int ix = i % w, iy = i / w;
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
  }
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
