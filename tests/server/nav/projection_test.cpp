#include "server/nav/projection.h"

#include <gtest/gtest.h>

#include <cmath>

#include "common/error.h"

namespace ans::nav {
namespace {

struct Patch {
  int V;
  std::vector<float> data;
  float obstacle(int i, int j) const { return data[static_cast<size_t>(i) * V + j]; }
  float explored(int i, int j) const { return data[static_cast<size_t>(V) * V + static_cast<size_t>(i) * V + j]; }
};

Patch project(const ProjectionConfig& cfg, const std::vector<float>& depth) {
  Patch p{cfg.vision_range, std::vector<float>(2 * cfg.patch_cells(), -1.0f)};
  DepthProjector(cfg).project(depth, p.data);
  return p;
}

TEST(DepthProjection, FrontalWallLandsInItsRow) {
  const ProjectionConfig cfg;
  // A wall facing the camera 2.02 m ahead: z-depth is constant over the image.
  const Patch p = project(cfg, std::vector<float>(128 * 128, 2.02f));
  const int wall_row = 63 - 40;  // forward 2.02 m is in [2.00, 2.05)
  for (int i = 0; i < 64; ++i) {
    for (int j = 0; j < 64; ++j) {
      const float expect = i == wall_row ? 1.0f : 0.0f;
      ASSERT_EQ(p.explored(i, j), expect) << i << "," << j;
      ASSERT_EQ(p.obstacle(i, j), expect) << i << "," << j;
    }
  }
}

TEST(DepthProjection, FloorIsExploredNotObstacleWithTheBlindSpotNearTheAgent) {
  const ProjectionConfig cfg;
  const double f = cfg.focal_px();
  std::vector<float> depth(128 * 128, 0.0f);
  for (int r = 64; r < 128; ++r) {
    const double v = r + 0.5 - 64.0;
    for (int c = 0; c < 128; ++c) depth[r * 128 + c] = static_cast<float>(cfg.camera_height_m * f / v);
  }
  const Patch p = project(cfg, depth);
  const double nearest = cfg.camera_height_m * f / 63.5;  // 1.26 m: the bottom image row
  const int nearest_row = 63 - static_cast<int>(std::floor(nearest / 0.05));
  int explored = 0;
  for (int i = 0; i < 64; ++i) {
    for (int j = 0; j < 64; ++j) {
      ASSERT_EQ(p.obstacle(i, j), 0.0f);
      if (i > nearest_row) {
        ASSERT_EQ(p.explored(i, j), 0.0f) << "blind spot row " << i;
      }
      explored += p.explored(i, j) > 0;
    }
  }
  EXPECT_EQ(p.explored(nearest_row, 32), 1.0f);
  EXPECT_EQ(p.explored(nearest_row, 31), 1.0f);
  EXPECT_GT(explored, 500);
}

TEST(DepthProjection, LeftOfTheAgentIsTheLeftOfThePatchAndHeightBinsApply) {
  const ProjectionConfig cfg;
  std::vector<float> depth(128 * 128, 0.0f);
  // Column 10 (u = -53.5 px): a point 1.0 m ahead is 53.5/64 m to the left.
  const int row_low = 127, row_mid = 60;  // far below the horizon (floor level) and near it (camera height)
  depth[row_low * 128 + 10] = 0.6f;       // up = 1.25 - 63.5 * 0.6 / 64 = 0.655: obstacle
  depth[row_mid * 128 + 10] = 1.0f;       // up = 1.25 + 3.5 / 64 = 1.305: obstacle
  depth[0 * 128 + 100] = 1.0f;            // up = 1.25 + 63.5 / 64 = 2.24: explored only
  const Patch p = project(cfg, depth);
  const int j_left = 32 + static_cast<int>(std::floor(-53.5 / 64.0 * 1.0 / 0.05));
  EXPECT_EQ(j_left, 15);
  EXPECT_EQ(p.obstacle(63 - 20, j_left), 1.0f);
  EXPECT_EQ(p.obstacle(63 - 12, 32 + static_cast<int>(std::floor(-53.5 / 64.0 * 0.6 / 0.05))), 1.0f);
  const int j_right = 32 + static_cast<int>(std::floor((100.5 - 64.0) / 64.0 * 1.0 / 0.05));
  EXPECT_GT(j_right, 32);
  EXPECT_EQ(p.explored(63 - 20, j_right), 1.0f);
  EXPECT_EQ(p.obstacle(63 - 20, j_right), 0.0f);
  float total = 0;
  for (float v : p.data) total += v;
  EXPECT_EQ(total, 5.0f);  // 3 explored + 2 obstacle cells, nothing else
}

TEST(DepthProjection, DepthBeyondTheVisionRangeIsIgnored) {
  const ProjectionConfig cfg;
  const Patch p = project(cfg, std::vector<float>(128 * 128, 3.3f));
  for (float v : p.data) ASSERT_EQ(v, 0.0f);
}

TEST(DepthProjection, WrongBufferSizesAreErrors) {
  const DepthProjector proj{ProjectionConfig{}};
  std::vector<float> depth(100), out(2 * 64 * 64);
  EXPECT_THROW(proj.project(depth, out), Error);
  depth.resize(128 * 128);
  out.resize(10);
  EXPECT_THROW(proj.project(depth, out), Error);
  ProjectionConfig bad;
  bad.hfov_deg = 180;
  EXPECT_THROW(DepthProjector{bad}, Error);
}

TEST(TruePoseChange, IsThePreviousFrameIncrement) {
  const Pose2 prev{1.0, 2.0, kPi / 2}, curr{1.0, 3.0, kPi / 2 + 0.1};
  const Pose2 d = true_pose_change(prev, curr);
  EXPECT_NEAR(d.x, 1.0, 1e-12);  // moved along its own forward axis (north)
  EXPECT_NEAR(d.y, 0.0, 1e-12);
  EXPECT_NEAR(d.theta, 0.1, 1e-12);
  const Pose2 back = prev * d;
  EXPECT_NEAR(back.x, curr.x, 1e-12);
  EXPECT_NEAR(back.y, curr.y, 1e-12);
}

}  // namespace
}  // namespace ans::nav
