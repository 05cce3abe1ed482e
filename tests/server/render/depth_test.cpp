// Depth against analytic geometry: a closed box room, z-depth computed by intersecting each pixel's ray with the
// six planes by hand.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "server/render/renderer.h"
#include "tests/server/render/test_meshes.h"

namespace ans::render {
namespace {

constexpr float kX0 = -2.0f, kX1 = 3.0f, kY0 = -1.5f, kY1 = 2.5f, kH = 2.6f;

// z-depth (along the optical axis) of pixel (row, col) in the box room, from the camera's geometry alone.
double analytic_depth(const CameraPose3& pose, const CameraConfig& cam, int row, int col) {
  const double tan_h = std::tan(deg2rad(cam.hfov_deg) / 2.0), tan_v = tan_h * cam.height / cam.width;
  const double a = ((col + 0.5) / cam.width * 2.0 - 1.0) * tan_h;   // to the right
  const double b = (1.0 - (row + 0.5) / cam.height * 2.0) * tan_v;  // up
  const Eigen::Vector3d d =
      pose.R_world_camera.col(0) - a * pose.R_world_camera.col(1) + b * pose.R_world_camera.col(2);
  const Eigen::Vector3d& o = pose.t_world_camera;
  const double lo[3] = {kX0, kY0, 0.0}, hi[3] = {kX1, kY1, kH};
  double t = std::numeric_limits<double>::infinity();
  for (int k = 0; k < 3; ++k) {
    if (d[k] > 1e-12) t = std::min(t, (hi[k] - o[k]) / d[k]);
    if (d[k] < -1e-12) t = std::min(t, (lo[k] - o[k]) / d[k]);
  }
  return t;  // d has unit forward component, so the ray parameter is the z-depth
}

struct PoseCase {
  double x, y, theta_deg, pitch_deg, wall_distance;  // wall_distance < 0: not checked (not facing a wall squarely)
};

TEST(RendererDepth, CentrePixelEqualsWallDistance) {
  const auto scene = RenderScene::build(testing::box_room(kX0, kX1, kY0, kY1, kH));
  const PoseCase cases[] = {
      {0.0, 0.0, 0.0, 0.0, kX1 - 0.0},      // east wall
      {1.0, 0.5, 90.0, 0.0, kY1 - 0.5},     // north wall
      {-1.0, 1.0, 180.0, 0.0, -1.0 - kX0},   // west wall
      {2.5, 2.0, -90.0, 0.0, 2.0 - kY0},    // south wall
      {-1.9, -1.4, 0.0, 0.0, kX1 + 1.9},    // from a corner, across the room
  };
  for (const auto& pc : cases) {
    CameraConfig cam;
    cam.width = cam.height = 65;  // odd: the centre pixel's ray is the optical axis
    cam.pitch_deg = pc.pitch_deg;
    Renderer renderer(cam, 2);
    const View view{scene.get(), Pose2{pc.x, pc.y, deg2rad(pc.theta_deg)}, 0.0};
    FrameBatch out;
    renderer.render(std::span(&view, 1), out);
    EXPECT_NEAR(out.depth(0)[32 * 65 + 32], pc.wall_distance, 1e-3) << "pose " << pc.x << "," << pc.y << "," << pc.theta_deg;
  }
}

TEST(RendererDepth, EveryPixelMatchesAnalyticZDepth) {
  const auto scene = RenderScene::build(testing::box_room(kX0, kX1, kY0, kY1, kH));
  const PoseCase cases[] = {{0.3, -0.2, 30.0, 0.0, -1}, {2.0, 1.0, 135.0, -20.0, -1}, {-1.0, 2.0, -60.0, 15.0, -1}};
  for (const auto& pc : cases) {
    CameraConfig cam;
    cam.width = 50;  // not a multiple of the 4-pixel tile: exercises partial tiles
    cam.height = 37;
    cam.hfov_deg = 79.0;
    cam.pitch_deg = pc.pitch_deg;
    cam.height_m = 1.1;
    Renderer renderer(cam, 2);
    const View view{scene.get(), Pose2{pc.x, pc.y, deg2rad(pc.theta_deg)}, 0.0};
    const CameraPose3 pose = camera_pose(view, cam);
    FrameBatch out;
    renderer.render(std::span(&view, 1), out);
    int bad = 0;
    for (int r = 0; r < cam.height; ++r)
      for (int c = 0; c < cam.width; ++c) {
        const double expect = analytic_depth(pose, cam, r, c);
        const double got = out.depth(0)[r * cam.width + c];
        if (std::fabs(got - expect) > 1e-3) ++bad;
      }
    EXPECT_EQ(bad, 0) << "pose " << pc.x << "," << pc.y << "," << pc.theta_deg;
  }
}

// A 100 x 100 m grey floor at z = 0 and nothing else: rays above the horizon hit nothing.
scene::Mesh large_floor() {
  scene::Mesh floor;
  floor.source = "test:floor";
  floor.materials.push_back({"floor", {0.5f, 0.5f, 0.5f}, -1});
  testing::add_quad(floor, {-50, -50, 0}, {50, -50, 0}, {50, 50, 0}, {-50, 50, 0}, 0);
  return floor;
}

// Every pixel whose ray hits nothing is black, in every view of a large batch on several threads: Embree does not
// write the barycentrics of missed lanes, and garbage there once turned such pixels white in some runs.
TEST(RendererDepth, EveryMissedPixelIsBlack) {
  const auto scene = RenderScene::build(large_floor());
  CameraConfig cam;
  cam.max_depth_m = 1000.0;  // so depth 0 means a miss
  Renderer renderer(cam, 2);
  std::vector<View> views;
  for (int i = 0; i < 32; ++i) views.emplace_back(scene.get(), Pose2{0.1 * i, -0.2 * i, 0.2 * i}, 0.0);
  FrameBatch out;
  for (int round = 0; round < 3; ++round) {
    renderer.render(views, out);
    for (size_t v = 0; v < views.size(); ++v) {
      const auto depth = out.depth(v);
      const auto rgb = out.rgb(v);
      int misses = 0, bad = 0;
      for (size_t p = 0; p < depth.size(); ++p)
        if (depth[p] == 0.0f) {
          ++misses;
          bad += rgb[3 * p] + rgb[3 * p + 1] + rgb[3 * p + 2] != 0;
        }
      ASSERT_GT(misses, 0);
      EXPECT_EQ(bad, 0) << "view " << v << ": " << bad << " of " << misses << " missed pixels not black";
    }
  }
}

TEST(RendererDepth, BeyondMaxDepthReadsZeroAndNothingHitReadsZero) {
  // Only a floor: rays above the horizon hit nothing.
  const auto scene = RenderScene::build(large_floor());
  CameraConfig cam;
  cam.width = cam.height = 64;
  cam.pitch_deg = -30.0;
  cam.max_depth_m = 3.0;
  Renderer renderer(cam, 1);
  const View view{scene.get(), Pose2{}, 0.0};
  FrameBatch out;
  renderer.render(std::span(&view, 1), out);
  const auto depth = out.depth(0);
  const auto rgb = out.rgb(0);
  EXPECT_EQ(depth[0], 0.0f);  // top-left: sky
  EXPECT_EQ(rgb[0] + rgb[1] + rgb[2], 0);
  EXPECT_GT(depth[63 * 64 + 32], 0.0f);  // bottom row: floor, close
  EXPECT_LE(depth[63 * 64 + 32], 3.0f);
  // A row that sees the floor beyond 3 m: colour but no depth.
  const int far_row = 20;
  EXPECT_EQ(depth[far_row * 64 + 32], 0.0f);
  EXPECT_GT(rgb[(far_row * 64 + 32) * 3], 0);
}

TEST(RendererDepth, GeneralPoseMatchesPlanarPose) {
  const auto scene = RenderScene::build(testing::box_room(kX0, kX1, kY0, kY1, kH));
  CameraConfig cam;
  cam.width = cam.height = 32;
  cam.pitch_deg = 10.0;
  Renderer renderer(cam, 1);
  View planar{scene.get(), Pose2{0.5, 0.25, 0.7}, 0.0};
  View general = planar;
  general.T_world_camera = camera_pose(planar, cam);
  general.T_world_agent = Pose2{};  // ignored when T_world_camera is set
  const View views[] = {planar, general};
  FrameBatch out;
  renderer.render(views, out);
  EXPECT_TRUE(std::equal(out.depth(0).begin(), out.depth(0).end(), out.depth(1).begin()));
  EXPECT_TRUE(std::equal(out.rgb(0).begin(), out.rgb(0).end(), out.rgb(1).begin()));
}

}  // namespace
}  // namespace ans::render
