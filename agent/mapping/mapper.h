#pragma once
// The classical mapper of the reference: depth -> ground-truth-style egocentric projection (server/nav) ->
// geocentric M x M map at the pose estimate, merged by element-wise max.
//
// Map frame ("episode frame"): the agent starts at the origin facing +x ("east"); the grid (grid.h convention,
// iy grows along +y, row-major by iy) has origin (-M/2, -M/2) * cell_m, so the start is the map centre. The pose
// estimate T_map_agent (odometry, or a learned pose estimator) is in this frame.
// Placement: every map cell whose centre falls inside the rotated patch samples it (nearest or bilinear) and keeps
// max(old, sample); inverse mapping, so a rotated patch leaves no holes. Values are in [0, 1].
#include <span>
#include <vector>

#include "agent/mapping/scan_match.h"
#include "common/geometry.h"
#include "server/nav/grid.h"
#include "server/nav/projection.h"

namespace ans::mapping {

struct MapperConfig {
  int map_size = 480;            // M: 480 for training (24 m), 960 for evaluation
  nav::ProjectionConfig projection;  // camera, 5 cm cells, vision range 64 (its cell_m is the map's)
  bool bilinear = false;         // patch sampling; the reference's grid_sample is bilinear
  // The classical pose: dead-reckoned odometry, or (enabled) odometry corrected by scan-to-map matching of each
  // projection before it is added (scan_match.h). Used by the classical perception (policies::DepthPerception).
  ScanMatchConfig scan_match;
  void validate() const;
};

// Per-environment state. reset() allocates once per map size; update() and aggregate() allocate nothing.
struct MapState {
  nav::Grid<float> obstacle, explored;  // M x M, probabilities / 0-1
  std::vector<float> ego;               // 2 x V x V scratch: the last egocentric projection
  std::vector<float> scan_points;       // scan matching scratch
};

class Mapper {
 public:
  explicit Mapper(const MapperConfig& config = {});
  const MapperConfig& config() const { return config_; }
  nav::GridSpec map_spec() const;

  void reset(MapState& state) const;
  // Projects a depth image (projection.h conventions) and aggregates it at the pose estimate.
  void update(MapState& state, std::span<const float> depth, const Pose2& T_map_agent) const;
  // The projection alone, into state.ego (update() = project() + aggregate()).
  void project(MapState& state, std::span<const float> depth) const;
  // Aggregates an egocentric 2 x V x V patch (obstacle, explored), e.g. the Neural SLAM mapper's prediction.
  void aggregate(MapState& state, std::span<const float> ego_patch, const Pose2& T_map_agent) const;

 private:
  MapperConfig config_;
  nav::DepthProjector projector_;
};

}  // namespace ans::mapping
