#include "agent/networks/spatial.h"

#include <torch/nn/functional/vision.h>

#include "common/error.h"

namespace ans::networks {
namespace F = torch::nn::functional;
namespace {

void check_pose(const torch::Tensor& p, const char* what) {
  require(p.dim() == 2 && p.size(1) == 3, std::string(what) + ": poses must be [N, 3]");
}

torch::Tensor sample(const torch::Tensor& input, const torch::Tensor& theta, int64_t out_h, int64_t out_w) {
  const auto grid = F::affine_grid(theta, {input.size(0), input.size(1), out_h, out_w}, /*align_corners=*/false);
  return F::grid_sample(input, grid,
                        F::GridSampleFuncOptions().mode(torch::kBilinear).padding_mode(torch::kZeros).align_corners(false));
}

}  // namespace

// Output normalised (xo, yo) of the current patch -> current agent frame: forward = (1 - yo) h, left = -xo h with
// h = V cell_m / 2. Previous frame: p_prev = T_prev_curr p_curr. Back to normalised input coordinates
// xi = -left_prev / h, yi = 1 - forward_prev / h; the result is affine in (xo, yo).
torch::Tensor ego_warp_theta(const torch::Tensor& change, int V, double cell_m) {
  check_pose(change, "ego_warp_theta");
  const double h = 0.5 * V * cell_m;
  const auto dx = change.select(1, 0), dy = change.select(1, 1);
  const auto c = change.select(1, 2).cos(), s = change.select(1, 2).sin();
  const auto row0 = torch::stack({c, s, -s - dy / h}, 1);
  const auto row1 = torch::stack({-s, c, 1 - c - dx / h}, 1);
  return torch::stack({row0, row1}, 1);
}

torch::Tensor warp_ego_to_current(const torch::Tensor& ego_prev, const torch::Tensor& change, double cell_m) {
  require(ego_prev.dim() == 4 && ego_prev.size(2) == ego_prev.size(3), "warp_ego_to_current: ego must be [N, C, V, V]");
  require(change.size(0) == ego_prev.size(0), "warp_ego_to_current: batch sizes differ");
  const int V = static_cast<int>(ego_prev.size(2));
  return sample(ego_prev, ego_warp_theta(change.to(ego_prev.options()), V, cell_m), V, V);
}

// Output normalised (xo, yo) of the map -> map metres x = xo R, y = yo R (R = M cell_m / 2); into the agent frame at
// (px, py, t): forward = c dx + s dy, left = -s dx + c dy; then patch normalised xi = -left / h, yi = 1 - forward / h.
torch::Tensor ego_to_map_theta(const torch::Tensor& pose, int V, int M, double cell_m) {
  check_pose(pose, "ego_to_map_theta");
  const double h = 0.5 * V * cell_m, R = 0.5 * M * cell_m, k = R / h;
  const auto px = pose.select(1, 0), py = pose.select(1, 1);
  const auto c = pose.select(1, 2).cos(), s = pose.select(1, 2).sin();
  const auto row0 = torch::stack({s * k, -c * k, (-s * px + c * py) / h}, 1);
  const auto row1 = torch::stack({-c * k, -s * k, 1 + (c * px + s * py) / h}, 1);
  return torch::stack({row0, row1}, 1);
}

torch::Tensor place_ego_in_map(const torch::Tensor& ego, const torch::Tensor& pose, int M, double cell_m) {
  require(ego.dim() == 4 && ego.size(2) == ego.size(3), "place_ego_in_map: ego must be [N, C, V, V]");
  require(pose.size(0) == ego.size(0), "place_ego_in_map: batch sizes differ");
  const int V = static_cast<int>(ego.size(2));
  return sample(ego, ego_to_map_theta(pose.to(ego.options()), V, M, cell_m), M, M);
}

torch::Tensor aggregate_into_map(const torch::Tensor& map, const torch::Tensor& ego, const torch::Tensor& pose,
                                 double cell_m) {
  require(map.dim() == 4 && map.size(2) == map.size(3) && map.size(1) == ego.size(1),
          "aggregate_into_map: map must be [N, C, M, M] with the patch's channels");
  return torch::maximum(map, place_ego_in_map(ego, pose, static_cast<int>(map.size(2)), cell_m));
}

torch::Tensor compose_pose(const torch::Tensor& pose, const torch::Tensor& change) {
  check_pose(pose, "compose_pose");
  check_pose(change, "compose_pose");
  const auto t = pose.select(1, 2), c = t.cos(), s = t.sin();
  const auto dx = change.select(1, 0), dy = change.select(1, 1);
  auto theta = t + change.select(1, 2);
  // Wrap to (-pi, pi]: pi - ((pi - a) mod 2 pi), with a floor-mod that is positive.
  const double two_pi = 2.0 * M_PI;
  theta = M_PI - torch::remainder(M_PI - theta, two_pi);
  return torch::stack({pose.select(1, 0) + c * dx - s * dy, pose.select(1, 1) + s * dx + c * dy, theta}, 1);
}

}  // namespace ans::networks
