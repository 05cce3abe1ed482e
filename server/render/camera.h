#pragma once
// The pinhole camera of every agent, and where it sits: a planar agent pose plus a fixed mount (height, pitch), or
// a general 3-D camera pose.
//
// Conventions (see docs/RENDERER.md): camera frame x forward (optical axis), y left, z up, like the agent frame.
// Image row 0 is the top, column 0 the left. Depth is z-depth (distance along the optical axis, like habitat's depth
// sensor) in metres, 0 where nothing is hit within max_depth_m.
#include <Eigen/Core>
#include <optional>

#include "common/geometry.h"

namespace ans::render {

class RenderScene;

struct CameraConfig {
  int width = 128;              // pixels
  int height = 128;             // pixels; square pixels, so the vertical FOV follows from the aspect ratio
  double hfov_deg = 90.0;       // horizontal field of view
  double height_m = 1.25;       // optical centre above the floor (View::floor_z)
  double pitch_deg = 0.0;       // tilt about the agent's y axis; positive looks up
  double max_depth_m = 10.0;    // depth beyond this reads 0 (no return); colour still sees the whole scene
  bool material_ids = false;    // also write per-pixel material ids (FrameBatch::material_id)

  void validate() const;        // throws ans::Error naming the bad field
  double vfov_deg() const;
  bool operator==(const CameraConfig&) const = default;
};

// A general camera pose: R_world_camera's columns are the camera's x (forward), y (left), z (up) axes in the world.
struct CameraPose3 {
  Eigen::Matrix3d R_world_camera = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t_world_camera = Eigen::Vector3d::Zero();
};

// One agent's view of one scene. The scene must outlive the render call.
struct View {
  View() = default;
  View(const RenderScene* scene_, const Pose2& T_world_agent_, double floor_z_ = 0.0)
      : scene(scene_), T_world_agent(T_world_agent_), floor_z(floor_z_) {}
  View(const RenderScene* scene_, const CameraPose3& T_world_camera_) : scene(scene_), T_world_camera(T_world_camera_) {}

  const RenderScene* scene = nullptr;
  Pose2 T_world_agent;          // agent frame: x forward, y left, z up; the camera looks along agent +x
  double floor_z = 0.0;         // world z of the floor the agent stands on; the camera sits height_m above it
  std::optional<CameraPose3> T_world_camera;  // when set, used instead of T_world_agent/floor_z/height/pitch
};

// The camera pose a View resolves to under a camera config (planar pose + mount, or the explicit 3-D pose).
CameraPose3 camera_pose(const View& view, const CameraConfig& camera);

}  // namespace ans::render
