#pragma once
// Plain-C++ inputs of the learned agent's networks (no LibTorch): the global policy's 8 x G x G map summary and
// the goal it picks, and frame downscaling to the networks' frame size.
#include <Eigen/Core>
#include <cstdint>
#include <span>

#include "agent/mapping/mapper.h"
#include "common/geometry.h"
#include "server/nav/grid.h"

namespace ans::learned {

// The global policy's view (the reference's layout): channels 0-3 = the L x L local window around the agent
// (obstacle, explored, current position, visited) max-pooled to G x G, channels 4-7 = the same four over the whole
// M x M map max-pooled to G x G. Rows follow the map's iy, columns its ix. Probabilities quantised to uint8 (x 255).
struct GlobalInputSpec {
  int M = 480;  // map side
  int L = 240;  // local window side (M / 2 as the reference, rounded down to a multiple of G)
  int G = 240;  // network input side; L and M must be multiples of G
  void validate() const;
  static GlobalInputSpec for_map(int M, int G);  // L = the multiple of G nearest below M / 2
};

// Fills out (8 x G x G) and returns the window's lower corner (cells), clamped so the window lies in the map.
// visited: the cells the pose estimate has been at (1 = visited). agent: the agent's cell.
Eigen::Vector2i build_global_input(const GlobalInputSpec& spec, const mapping::MapState& map,
                                   const nav::Grid<std::uint8_t>& visited, const Eigen::Vector2i& agent,
                                   std::span<std::uint8_t> out);

// The long-term goal (map frame, metres) of a pre-sigmoid action: cell = floor(sigmoid(action) x G) of the G x G
// window (x = action[0] along ix, y = action[1] along iy), its centre in map cells, then metres.
Eigen::Vector2d goal_from_action(const GlobalInputSpec& spec, const nav::GridSpec& map, const Eigen::Vector2i& corner,
                                 float action_x, float action_y);

// The pose change the agent composes (T_map_agent(k) = T_map_agent(k-1) * this): the odometry plus the pose
// estimator's correction, componentwise in the previous pose's frame, angle wrapped. The trainer's target for the
// correction is true change - odometry, angle wrapped (trainer/slam_update.cpp), so a perfect correction gives the
// true change exactly; tests/trainer/slam_pipeline_test.cpp holds the two sides together.
Pose2 corrected_pose_change(const Pose2& odometry, float dx_m, float dy_m, float dtheta_rad);

// Box-filters an S_in x S_in x 3 frame to S_out x S_out x 3 (S_in a multiple of S_out; a copy when equal).
void downscale_rgb(std::span<const std::uint8_t> in, int S_in, std::span<std::uint8_t> out, int S_out);

}  // namespace ans::learned
