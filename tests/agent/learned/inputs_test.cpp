#include "agent/learned/inputs.h"

#include <gtest/gtest.h>

#include "common/error.h"

namespace ans::learned {
namespace {

mapping::MapState empty_map(int M, nav::GridSpec& spec) {
  spec.width = spec.height = M;
  spec.cell_m = 0.05;
  spec.origin = Eigen::Vector2d::Constant(-0.5 * M * spec.cell_m);
  mapping::MapState s;
  s.obstacle = nav::Grid<float>(spec, 0.0f);
  s.explored = nav::Grid<float>(spec, 0.0f);
  return s;
}

TEST(GlobalInput, PoolsTheWindowAndTheWholeMapAtTheRightCells) {
  nav::GridSpec spec;
  mapping::MapState map = empty_map(128, spec);
  nav::Grid<std::uint8_t> visited(spec, 0);
  const GlobalInputSpec gs = GlobalInputSpec::for_map(128, 16);  // window 64, pooled 4x; the map pooled 8x
  ASSERT_EQ(gs.L, 64);
  map.obstacle.at(70, 50) = 0.5f;   // in the window around (64, 64): local cell ((70-32)/4, (50-32)/4) = (9, 4)
  map.explored.at(5, 120) = 1.0f;   // outside the window: only the whole-map channel (0, 15)
  visited.at(64, 64) = 1;
  std::vector<std::uint8_t> out(8 * 16 * 16);
  const Eigen::Vector2i corner = build_global_input(gs, map, visited, {64, 64}, out);
  EXPECT_EQ(corner, Eigen::Vector2i(32, 32));
  auto at = [&](int ch, int gx, int gy) { return out[(ch * 16 + gy) * 16 + gx]; };
  EXPECT_EQ(at(0, 9, 4), 128);  // 0.5 x 255 rounded
  EXPECT_EQ(at(4, 70 / 8, 50 / 8), 128);
  EXPECT_EQ(at(1, 0, 15), 0);
  EXPECT_EQ(at(5, 0, 15), 255);
  EXPECT_EQ(at(2, 8, 8), 255);  // the agent's 3 x 3 block around (64, 64) -> local (32, 32) / 4
  EXPECT_EQ(at(3, 8, 8), 255);
  EXPECT_EQ(at(6, 8, 8), 255);
  int set = 0;
  for (std::uint8_t v : out) set += v > 0;
  EXPECT_EQ(set, 1 + 4 + 1 + 1 + 1 + 4 + 1);  // nothing else lit; the 3 x 3 block straddles 2 x 2 pooled cells
}

TEST(GlobalInput, ClampsTheWindowAtTheMapEdgeAndMapsActionsIntoIt) {
  nav::GridSpec spec;
  mapping::MapState map = empty_map(128, spec);
  nav::Grid<std::uint8_t> visited(spec, 0);
  const GlobalInputSpec gs = GlobalInputSpec::for_map(128, 16);
  std::vector<std::uint8_t> out(8 * 16 * 16);
  EXPECT_EQ(build_global_input(gs, map, visited, {2, 127}, out), Eigen::Vector2i(0, 64));
  // action 0 -> sigmoid 0.5 -> the window's middle cell (8 of 16): cell centre (8 + 0.5) x 4 from the corner.
  const Eigen::Vector2d g = goal_from_action(gs, spec, {0, 64}, 0.0f, 0.0f);
  EXPECT_NEAR(g.x(), spec.origin.x() + 34.0 * 0.05, 1e-9);
  EXPECT_NEAR(g.y(), spec.origin.y() + (64 + 34.0) * 0.05, 1e-9);
  const Eigen::Vector2d far = goal_from_action(gs, spec, {0, 64}, 50.0f, -50.0f);  // saturated: last / first cell
  EXPECT_NEAR(far.x(), spec.origin.x() + 62.0 * 0.05, 1e-9);
  EXPECT_NEAR(far.y(), spec.origin.y() + (64 + 2.0) * 0.05, 1e-9);
  std::vector<std::uint8_t> wrong(10);
  EXPECT_THROW(build_global_input(gs, map, visited, {2, 2}, wrong), Error);
  EXPECT_THROW(GlobalInputSpec::for_map(120, 32), Error);  // 120 is no multiple of 32
}

TEST(DownscaleRgb, AveragesBlocksAndCopiesAtTheSameSize) {
  std::vector<std::uint8_t> in(4 * 4 * 3), out(2 * 2 * 3);
  for (std::size_t i = 0; i < in.size(); ++i) in[i] = static_cast<std::uint8_t>(i);
  downscale_rgb(in, 4, out, 2);
  // Top-left block: pixels (0,0) (0,1) (1,0) (1,1), red = 0, 3, 12, 15 -> 7.5 rounded half up = 8.
  EXPECT_EQ(out[0], 8);
  EXPECT_EQ(out[3 * 3 + 2], (32 + 35 + 44 + 47 + 2) / 4);  // bottom-right block, blue
  std::vector<std::uint8_t> same(in.size());
  downscale_rgb(in, 4, same, 4);
  EXPECT_EQ(same, in);
  std::vector<std::uint8_t> odd(3 * 3 * 3);
  EXPECT_THROW(downscale_rgb(in, 4, odd, 3), Error);
}

}  // namespace
}  // namespace ans::learned
