#pragma once
// Frontiers for frontier-based exploration (the paper's FBE ablation: the closest frontier is the long-term goal).
// A frontier cell is an explored, free cell of the predicted map with an unexplored 4-neighbour. Frontier cells are
// clustered by 8-connectivity; clusters smaller than min_cluster_cells are noise (single unexplored holes between
// rays) and ignored. The goal is the frontier cell closest to the agent by geodesic distance.
#include <Eigen/Core>
#include <cstdint>
#include <limits>
#include <span>
#include <vector>

#include "server/nav/grid.h"

namespace ans::policies {

struct FrontierConfig {
  float obstacle_threshold = 0.5f;  // predicted obstacle probability above this = obstacle
  float explored_threshold = 0.5f;  // predicted explored probability above this = explored
  int min_cluster_cells = 6;        // 6 cells = 30 cm of frontier at 5 cm cells
  double min_goal_distance_m = 0.5; // prefer frontiers at least this far (a nearer one is about to be seen anyway)
  // Frontier cells often lie in the planner's obstacle dilation (next to walls, in door jambs): such a cell counts
  // as reachable through the nearest reachable cell within reach_cells, which then is the goal.
  int reach_cells = 3;
  void validate() const;
};

struct FrontierCluster {
  int cells = 0;
  Eigen::Vector2i closest{-1, -1};                            // the reachable cell nearest the agent
  float distance_m = std::numeric_limits<float>::infinity();   // its geodesic distance, inf = unreachable
  Eigen::Vector2i closest_far{-1, -1};                        // same, among those >= min_goal_distance_m
  float distance_far_m = std::numeric_limits<float>::infinity();
  Eigen::Vector2d centroid{0.0, 0.0};                      // mean cell index (for pictures and tests)
};

// Buffers are kept between calls: after the first call on a map size, find() allocates nothing.
class FrontierFinder {
 public:
  explicit FrontierFinder(FrontierConfig config = {});

  // Labels frontier cells and builds clusters. distance_m: geodesic distance from the agent per cell (inf where
  // unreachable; e.g. nav::FastMarching::distances()), one value per map cell; empty = no distances (clusters keep
  // distance inf).
  // excluded: optional, one value per cell; nonzero cells are never frontiers (e.g. goals that proved useless).
  const std::vector<FrontierCluster>& find(const nav::Grid<float>& obstacle, const nav::Grid<float>& explored,
                                           std::span<const float> distance_m = {},
                                           std::span<const uint8_t> excluded = {});

  // find() in two parts, for a distance field that grows (a march bounded by doubling distances): label() finds the
  // frontier cells and clusters (clusters keep distance inf), measure() sets the clusters' distances from a field.
  void label(const nav::Grid<float>& obstacle, const nav::Grid<float>& explored,
             std::span<const uint8_t> excluded = {});
  void measure(std::span<const float> distance_m);

  // The closest reachable frontier cell of the last find() (clusters with >= min_cluster_cells), preferring
  // those at least min_goal_distance_m away; false when no reachable frontier is left.
  bool closest(Eigen::Vector2i& cell, float& distance_m) const;

  const std::vector<FrontierCluster>& clusters() const { return clusters_; }
  // Per cell: 0 = not a frontier, k > 0 = frontier of cluster k - 1 (small clusters included).
  const std::vector<int32_t>& labels() const { return labels_; }
  const FrontierConfig& config() const { return config_; }

 private:
  FrontierConfig config_;
  std::vector<uint8_t> frontier_;
  std::vector<int32_t> labels_;
  std::vector<int32_t> candidates_;     // the frontier cells in index order
  std::vector<int32_t> members_;        // the frontier cells, cluster by cluster
  std::vector<size_t> cluster_begin_;   // cluster k's cells: members_[cluster_begin_[k], cluster_begin_[k + 1])
  std::vector<FrontierCluster> clusters_;
  nav::GridSpec spec_;
};

}  // namespace ans::policies
