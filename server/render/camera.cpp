#include "server/render/camera.h"

#include <cmath>
#include <string>

#include "common/error.h"

namespace ans::render {

void CameraConfig::validate() const {
  auto bad = [](const std::string& what) { throw Error("camera config: " + what); };
  // 4096 keeps width*height*N well inside int arithmetic for any sane batch.
  if (width < 1 || width > 4096) bad("width must be in [1, 4096], got " + std::to_string(width));
  if (height < 1 || height > 4096) bad("height must be in [1, 4096], got " + std::to_string(height));
  if (!(hfov_deg > 0.0 && hfov_deg < 180.0)) bad("hfov_deg must be in (0, 180), got " + std::to_string(hfov_deg));
  if (!std::isfinite(height_m)) bad("height_m must be finite");
  if (!(pitch_deg >= -90.0 && pitch_deg <= 90.0)) bad("pitch_deg must be in [-90, 90], got " + std::to_string(pitch_deg));
  if (!(max_depth_m > 0.0 && std::isfinite(max_depth_m)))
    bad("max_depth_m must be positive and finite, got " + std::to_string(max_depth_m));
}

double CameraConfig::vfov_deg() const {
  const double tan_h = std::tan(deg2rad(hfov_deg) / 2.0);
  return rad2deg(2.0 * std::atan(tan_h * height / width));
}

CameraPose3 camera_pose(const View& view, const CameraConfig& camera) {
  if (view.T_world_camera) return *view.T_world_camera;
  const double c = std::cos(view.T_world_agent.theta), s = std::sin(view.T_world_agent.theta);
  const double pitch = deg2rad(camera.pitch_deg);
  const double cp = std::cos(pitch), sp = std::sin(pitch);
  CameraPose3 pose;
  pose.R_world_camera.col(0) = Eigen::Vector3d(c * cp, s * cp, sp);     // forward
  pose.R_world_camera.col(1) = Eigen::Vector3d(-s, c, 0.0);             // left
  pose.R_world_camera.col(2) = Eigen::Vector3d(-c * sp, -s * sp, cp);   // up
  pose.t_world_camera = Eigen::Vector3d(view.T_world_agent.x, view.T_world_agent.y, view.floor_z + camera.height_m);
  return pose;
}

}  // namespace ans::render
