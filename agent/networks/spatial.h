#pragma once
// Differentiable spatial transforms (affine_grid + grid_sample, bilinear, zero padding, align_corners = false so
// that cell centres sit at +0.5 as in server/nav/patch_placement.h). A LibTorch header: torch TUs only.
//
// Egocentric patch (projection.h): V x V cells of cell_m, row 0 farthest, the agent at the middle of the bottom
// edge facing "up". Geocentric map: [N, 2, M, M], row = iy (grows along +y), column = ix (+x), origin at
// (-M/2, -M/2) cells so the episode start is the centre (agent/mapping/mapper.h). Poses [N, 3] = (x m, y m,
// theta rad); pose changes [N, 3] = (dx forward, dy left, dtheta) in the earlier pose's frame.
//
// Each transform is one rotation + translation composed into a single affine map, so content is interpolated once
// (the reference resamples twice: rotation then translation).
#include <torch/types.h>

namespace ans::networks {

// theta [N, 2, 3] for affine_grid: output = current patch, input = previous patch, given the pose change
// T_prev_curr (the current pose in the previous frame).
torch::Tensor ego_warp_theta(const torch::Tensor& pose_change, int V, double cell_m);
// The previous prediction as seen from the current pose (cells the previous view did not cover are 0).
torch::Tensor warp_ego_to_current(const torch::Tensor& ego_prev, const torch::Tensor& pose_change, double cell_m);

// theta [N, 2, 3]: output = map (M x M), input = egocentric patch placed at T_map_agent.
torch::Tensor ego_to_map_theta(const torch::Tensor& T_map_agent, int V, int M, double cell_m);
// The patch resampled into map cells at the pose ([N, 2, M, M], 0 outside the patch).
torch::Tensor place_ego_in_map(const torch::Tensor& ego, const torch::Tensor& T_map_agent, int M, double cell_m);
// Element-wise max of the map and the placed patch (differentiable in ego and the pose).
torch::Tensor aggregate_into_map(const torch::Tensor& map, const torch::Tensor& ego, const torch::Tensor& T_map_agent,
                                 double cell_m);

// T_map_agent * change, theta wrapped to (-pi, pi] (Pose2::operator* on a batch).
torch::Tensor compose_pose(const torch::Tensor& T_map_agent, const torch::Tensor& change);

}  // namespace ans::networks
