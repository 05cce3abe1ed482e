#include "agent/mapping/mapper.h"

#include <gtest/gtest.h>

#include "common/error.h"

namespace ans::mapping {
namespace {

constexpr int V = 64;

int count_nonzero(const nav::Grid<float>& g) {
  int n = 0;
  for (float v : g.data) n += v > 0.0f;
  return n;
}

TEST(Mapper, StartsCenteredAndPlacesAPatchAtARotatedPose) {
  MapperConfig cfg;
  cfg.map_size = 240;
  const Mapper mapper(cfg);
  MapState st;
  mapper.reset(st);
  EXPECT_EQ(st.obstacle.spec.cell_of(0.01, 0.01), Eigen::Vector2i(120, 120));
  std::vector<float> ego(2 * V * V, 0.0f);
  ego[23 * V + 40] = 1.0f;  // obstacle: forward [2.0, 2.05), right [0.4, 0.45)
  for (int k = 0; k < V * V; ++k) ego[V * V + k] = 1.0f;
  const Pose2 T_map_agent{1.0, 0.5, kPi / 2};  // facing +y: right is +x
  mapper.aggregate(st, ego, T_map_agent);
  EXPECT_EQ(count_nonzero(st.obstacle), 1);
  const Eigen::Vector2i c = st.obstacle.spec.cell_of(1.0 + 0.425, 0.5 + 2.025);
  EXPECT_EQ(st.obstacle.at(c.x(), c.y()), 1.0f);
  EXPECT_EQ(count_nonzero(st.explored), V * V);
  const Eigen::Vector2i behind = st.explored.spec.cell_of(1.0, 0.45);
  EXPECT_EQ(st.explored.at(behind.x(), behind.y()), 0.0f);
}

TEST(Mapper, MergesByElementWiseMax) {
  MapperConfig cfg;
  cfg.map_size = 160;
  const Mapper mapper(cfg);
  MapState st;
  mapper.reset(st);
  const float* storage = st.obstacle.data.data();
  const Eigen::Vector2i c = st.obstacle.spec.cell_of(1.025, 0.0);  // forward [1.0, 1.05), right [0, 0.05)
  for (float v : {0.3f, 0.7f, 0.2f}) {
    std::vector<float> ego(2 * V * V, 0.0f);
    ego[(V - 1 - 20) * V + 32] = v;
    mapper.aggregate(st, ego, {0.0, 0.02, 0.0});
  }
  EXPECT_FLOAT_EQ(st.obstacle.at(c.x(), c.y() - 1), 0.7f);
  EXPECT_EQ(st.obstacle.data.data(), storage);
  mapper.reset(st);
  EXPECT_EQ(count_nonzero(st.obstacle), 0);
  EXPECT_EQ(st.obstacle.data.data(), storage);
}

TEST(Mapper, DepthOfAFrontalWallBecomesAMapColumn) {
  MapperConfig cfg;
  cfg.map_size = 240;
  const Mapper mapper(cfg);
  MapState st;
  mapper.reset(st);
  mapper.update(st, std::vector<float>(128 * 128, 2.02f), {0.0, 0.0, 0.0});
  EXPECT_EQ(count_nonzero(st.obstacle), V);
  for (int iy = 120 - 32; iy < 120 + 32; ++iy) ASSERT_EQ(st.obstacle.at(120 + 40, iy), 1.0f) << iy;
  EXPECT_THROW(mapper.update(st, std::vector<float>(10, 1.0f), {}), Error);
}

TEST(Mapper, BilinearSamplingKeepsUniformPatchesAndBadConfigIsAnError) {
  MapperConfig cfg;
  cfg.map_size = 200;
  cfg.bilinear = true;
  const Mapper mapper(cfg);
  MapState st;
  mapper.reset(st);
  mapper.aggregate(st, std::vector<float>(2 * V * V, 0.5f), {0.3, -0.2, 0.4});
  const Eigen::Vector2i c = st.obstacle.spec.cell_of(0.3 + 1.5 * std::cos(0.4), -0.2 + 1.5 * std::sin(0.4));
  EXPECT_FLOAT_EQ(st.obstacle.at(c.x(), c.y()), 0.5f);
  MapperConfig bad;
  bad.map_size = 31;
  EXPECT_THROW(Mapper{bad}, Error);
}

}  // namespace
}  // namespace ans::mapping
