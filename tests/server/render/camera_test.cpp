#include <gtest/gtest.h>

#include <string>

#include "common/error.h"
#include "server/render/camera.h"
#include "server/render/renderer.h"

namespace ans::render {
namespace {

void expect_invalid(const CameraConfig& c, const std::string& field) {
  try {
    c.validate();
    ADD_FAILURE() << "expected an error naming " << field;
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
  }
}

TEST(CameraConfig, DefaultsArePaperCamera) {
  const CameraConfig c;
  EXPECT_NO_THROW(c.validate());
  EXPECT_EQ(c.width, 128);
  EXPECT_EQ(c.height, 128);
  EXPECT_DOUBLE_EQ(c.hfov_deg, 90.0);
  EXPECT_DOUBLE_EQ(c.height_m, 1.25);
  EXPECT_NEAR(c.vfov_deg(), 90.0, 1e-9);
}

TEST(CameraConfig, RejectsBadFields) {
  CameraConfig c;
  c.width = 0;
  expect_invalid(c, "width");
  c = {};
  c.height = -3;
  expect_invalid(c, "height");
  c = {};
  c.hfov_deg = 180.0;
  expect_invalid(c, "hfov_deg");
  c = {};
  c.hfov_deg = 0.0;
  expect_invalid(c, "hfov_deg");
  c = {};
  c.pitch_deg = 95.0;
  expect_invalid(c, "pitch_deg");
  c = {};
  c.max_depth_m = 0.0;
  expect_invalid(c, "max_depth_m");
  c = {};
  c.height_m = std::nan("");
  expect_invalid(c, "height_m");
}

TEST(Renderer, RejectsBadConfigAndViews) {
  CameraConfig c;
  c.width = -1;
  EXPECT_THROW(Renderer(c, 1), Error);
  EXPECT_THROW(Renderer(CameraConfig{}, -2), Error);
  Renderer r(CameraConfig{}, 1);
  const View no_scene{};
  FrameBatch out;
  EXPECT_THROW(r.render(std::span(&no_scene, 1), out), Error);
}

TEST(CameraPose, PlanarPoseLooksAlongAgentX) {
  CameraConfig c;
  c.pitch_deg = 0.0;
  const View v{nullptr, Pose2{1.0, 2.0, kPi / 2}, 0.5};
  const CameraPose3 p = camera_pose(v, c);
  EXPECT_TRUE(p.t_world_camera.isApprox(Eigen::Vector3d(1.0, 2.0, 1.75)));
  EXPECT_TRUE(p.R_world_camera.col(0).isApprox(Eigen::Vector3d(0, 1, 0), 1e-12));   // forward = north
  EXPECT_TRUE(p.R_world_camera.col(1).isApprox(Eigen::Vector3d(-1, 0, 0), 1e-12));  // left = west
  EXPECT_TRUE(p.R_world_camera.col(2).isApprox(Eigen::Vector3d(0, 0, 1), 1e-12));
  c.pitch_deg = 30.0;  // positive pitch looks up
  EXPECT_GT(camera_pose(v, c).R_world_camera(2, 0), 0.49);
}

}  // namespace
}  // namespace ans::render
