#pragma once
// Pictures like Figure 4 of Active Neural SLAM, drawn on the ground-truth grid (north up):
//   ground-truth obstacles grey, explored area light blue, predicted obstacles over them (dark green where the
//   ground truth has an obstacle within one cell, light green for false positives), the true trajectory dark red,
//   the pose estimates light red, long-term goals as blue circles, the agent's last pose as a red arrow.
#include <Eigen/Core>
#include <cstdint>
#include <span>

#include "agent/viz/image.h"
#include "common/geometry.h"
#include "server/nav/grid.h"

namespace ans::viz {

namespace colors {
constexpr Rgb kBackground{255, 255, 255};
constexpr Rgb kGroundTruthObstacle{150, 150, 150};
constexpr Rgb kExplored{200, 225, 250};
constexpr Rgb kCorrectObstacle{30, 110, 40};
constexpr Rgb kFalseObstacle{150, 225, 150};
constexpr Rgb kTrueTrajectory{180, 0, 0};
constexpr Rgb kEstimatedTrajectory{255, 120, 120};
constexpr Rgb kGoal{30, 60, 230};
}  // namespace colors

// A predicted (agent) map: its grid lives in the map frame, which sits at T_world_map in the world.
struct PredictedMap {
  const nav::Grid<float>* obstacle = nullptr;  // probabilities 0..1
  const nav::Grid<float>* explored = nullptr;
  Pose2 T_world_map;
  float threshold = 0.5f;
};

struct FigureInputs {
  const nav::Grid<uint8_t>* gt_obstacle = nullptr;  // required: defines the picture's extent and resolution
  PredictedMap predicted;                           // optional layers (null grids are skipped)
  const nav::Grid<uint8_t>* gt_explored = nullptr;  // optional: explored from the ground truth instead of the map
  std::span<const Pose2> true_trajectory;           // world frame
  std::span<const Pose2> estimated_trajectory;      // world frame
  std::span<const Eigen::Vector2d> goals;           // world frame
  int pixels_per_cell = 2;
};

Image render_figure(const FigureInputs& in);

}  // namespace ans::viz
