// The differentiable spatial transforms against analytic rotations/translations and the classical mapper.
#include <torch/torch.h>

#include <cmath>

#include "agent/mapping/mapper.h"
#include "agent/networks/spatial.h"
#include "common/geometry.h"

namespace ans::networks {
namespace {

constexpr double kCell = 0.05;
constexpr int V = 32;

// Centre of patch cell (i, j) in the agent frame (projection.h): forward, left.
Pose2 cell_point(int i, int j) { return {(V - i - 0.5) * kCell, -(j - V / 2 + 0.5) * kCell, 0.0}; }

// The patch cell containing an agent-frame point.
std::pair<int, int> cell_of_point(double fwd, double left) {
  return {static_cast<int>(std::floor(V - fwd / kCell)), static_cast<int>(std::floor(-left / kCell + V / 2.0))};
}

torch::Tensor one_hot_patch(int i, int j) {
  auto p = torch::zeros({1, 2, V, V});
  p.index_put_({0, torch::indexing::Slice(), i, j}, 1.0);
  return p;
}

std::pair<int64_t, int64_t> argmax2d(const torch::Tensor& img) {
  const int64_t k = img.flatten().argmax().item<int64_t>();
  return {k / img.size(1), k % img.size(1)};
}

TEST(SpatialTransform, ZeroChangeIsIdentity) {
  const auto p = torch::rand({3, 2, V, V});
  EXPECT_TRUE(torch::allclose(warp_ego_to_current(p, torch::zeros({3, 3}), kCell), p, 1e-5, 1e-5));
}

// A cell seen before the move lands where the inverse pose change puts its centre; cell-aligned moves and 90 deg
// turns keep centres on centres, so the transform is exact.
TEST(SpatialTransform, MatchesAnalyticRotationAndTranslation) {
  struct Case { double dx_cells, dy_cells, dtheta_deg; int i, j; };
  const Case cases[] = {{3, 0, 0, 10, 16},  {0, 2, 0, 10, 12},   {-2, -1, 0, 20, 20}, {0, 0, 90, 20, 6},
                        {0, 0, -90, 20, 25}, {2, 1, 90, 20, 6}, {0, 0, 90, 12, 25},  {0, 0, 180, 30, 16}};
  int in_view = 0;
  for (const Case& c : cases) {
    const Pose2 change{c.dx_cells * kCell, c.dy_cells * kCell, deg2rad(c.dtheta_deg)};
    const Pose2 q = change.inverse() * cell_point(c.i, c.j);  // the point in the current frame
    const auto [ei, ej] = cell_of_point(q.x, q.y);
    const auto t = torch::tensor({change.x, change.y, change.theta}, torch::kFloat32).view({1, 3});
    const auto out = warp_ego_to_current(one_hot_patch(c.i, c.j), t, kCell);
    if (ei < 0 || ei >= V || ej < 0 || ej >= V) {
      EXPECT_LT(out.abs().max().item<float>(), 1e-5) << "moved out of view: " << c.i << "," << c.j;
      continue;
    }
    const auto [gi, gj] = argmax2d(out[0][0]);
    EXPECT_EQ(gi, ei) << c.dx_cells << " " << c.dy_cells << " " << c.dtheta_deg;
    EXPECT_EQ(gj, ej) << c.dx_cells << " " << c.dy_cells << " " << c.dtheta_deg;
    EXPECT_NEAR(out[0][0][gi][gj].item<float>(), 1.0f, 1e-4);
    EXPECT_NEAR(out.sum().item<float>(), 2.0f, 1e-3);  // both channels, mass kept
    ++in_view;
  }
  EXPECT_EQ(in_view, 6);
}

TEST(SpatialTransform, PlacesPatchCellsAtTheirWorldCells) {
  const int M = 96;
  nav::GridSpec spec;
  spec.cell_m = kCell;
  spec.width = spec.height = M;
  spec.origin = Eigen::Vector2d::Constant(-0.5 * M * kCell);
  const Pose2 poses[] = {{0, 0, 0}, {0.5, -0.25, deg2rad(90)}, {-0.3, 0.4, deg2rad(180)}, {0.1, 0.2, deg2rad(-90)}};
  for (const Pose2& T_map_agent : poses) {
    const int i = 9, j = 21;
    const Pose2 w = T_map_agent * cell_point(i, j);
    const Eigen::Vector2i cell = spec.cell_of(w.x, w.y);
    const auto pose = torch::tensor({T_map_agent.x, T_map_agent.y, T_map_agent.theta}, torch::kFloat32).view({1, 3});
    const auto map = place_ego_in_map(one_hot_patch(i, j), pose, M, kCell);
    const auto [iy, ix] = argmax2d(map[0][1]);
    EXPECT_EQ(ix, cell.x());
    EXPECT_EQ(iy, cell.y());
    EXPECT_NEAR(map[0][1][iy][ix].item<float>(), 1.0f, 1e-4);
  }
}

// Same placement as the classical mapper's bilinear mode (a patch with a zero border, where both methods differ
// only in how they treat the edge).
TEST(SpatialTransform, AggregationAgreesWithTheClassicalMapper) {
  mapping::MapperConfig cfg;
  cfg.map_size = 128;
  cfg.projection.vision_range = 64;
  cfg.bilinear = true;
  const mapping::Mapper mapper(cfg);
  mapping::MapState state;
  mapper.reset(state);
  torch::manual_seed(5);
  auto patch = torch::zeros({1, 2, 64, 64});
  patch.index_put_({0, torch::indexing::Slice(), torch::indexing::Slice(2, 62), torch::indexing::Slice(2, 62)},
                   torch::rand({2, 60, 60}));
  auto map = torch::zeros({1, 2, 128, 128});
  for (const Pose2& T : {Pose2{0.1, -0.2, 0.3}, Pose2{-0.7, 0.45, 2.5}}) {
    std::vector<float> ego(patch.data_ptr<float>(), patch.data_ptr<float>() + patch.numel());
    mapper.aggregate(state, ego, T);
    map = aggregate_into_map(map, patch, torch::tensor({T.x, T.y, T.theta}).view({1, 3}).to(torch::kFloat32), kCell);
  }
  const auto obs = torch::from_blob(state.obstacle.data.data(), {128, 128});
  const auto exp = torch::from_blob(state.explored.data.data(), {128, 128});
  EXPECT_GT(obs.sum().item<float>(), 100.0f);
  EXPECT_LT((map[0][0] - obs).abs().max().item<float>(), 2e-3);
  EXPECT_LT((map[0][1] - exp).abs().max().item<float>(), 2e-3);
}

TEST(SpatialTransform, AggregationIsDifferentiable) {
  auto ego = torch::rand({2, 2, V, V}, torch::requires_grad());
  auto pose = torch::tensor({{0.1, 0.0, 0.2}, {-0.2, 0.1, -1.0}}, torch::requires_grad());
  const auto map = aggregate_into_map(torch::zeros({2, 2, 64, 64}), ego, pose, kCell);
  map.sum().backward();
  EXPECT_GT(ego.grad().abs().sum().item<float>(), 0.0f);
  EXPECT_GT(pose.grad().abs().sum().item<float>(), 0.0f);
}

TEST(SpatialTransform, ComposePoseMatchesPose2) {
  const Pose2 a{0.3, -1.2, 2.9}, b{0.25, 0.05, 0.5};
  const Pose2 c = a * b;
  const auto t = compose_pose(torch::tensor({a.x, a.y, a.theta}, torch::kFloat64).view({1, 3}),
                              torch::tensor({b.x, b.y, b.theta}, torch::kFloat64).view({1, 3}));
  EXPECT_NEAR(t[0][0].item<double>(), c.x, 1e-12);
  EXPECT_NEAR(t[0][1].item<double>(), c.y, 1e-12);
  EXPECT_NEAR(t[0][2].item<double>(), c.theta, 1e-12);
}

}  // namespace
}  // namespace ans::networks
