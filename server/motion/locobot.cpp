// The built-in `locobot` model: the paper's six mixtures (server/motion/data/locobot_noise_gmms.json, compiled in
// by CMake as kLocobotGmmsJson), converted from the reference code's stored convention.
#include <nlohmann/json.hpp>

#include "common/error.h"
#include "common/geometry.h"
#include "server/motion/model.h"

namespace ans::motion {

extern const char* const kLocobotGmmsJson;

namespace {

// The reference applies a stored sample (x, y, theta_deg) as the motion (x, -y, -theta) in a counter-clockwise
// x-forward/y-left frame, theta wrapped to (-180, 180]; the linear map J = diag(1, -1, -pi/180) carries means and
// covariances (J Sigma J^T) over exactly.
Gmm3 convert(const nlohmann::json& g, const std::string& what) {
  const Vec3 jd{1.0, -1.0, -kPi / 180.0};
  Gmm3 out;
  const auto& w = g.at("weights");
  for (size_t k = 0; k < w.size(); ++k) {
    Gaussian3 c;
    c.weight = w[k].get<double>();
    for (int i = 0; i < 3; ++i) {
      double v = g.at("means")[k][i].get<double>();
      if (i == 2) v = rad2deg(wrap_angle(deg2rad(-v)));  // 348.5 deg stored -> +11.5 deg
      c.mean[i] = i == 2 ? deg2rad(v) : jd[i] * v;
      for (int j = 0; j < 3; ++j) c.cov[i * 3 + j] = jd[i] * jd[j] * g.at("covariances")[k][i][j].get<double>();
    }
    out.components.push_back(c);
  }
  out.finalize(what);
  return out;
}

}  // namespace

MotionModel locobot_model() {
  const auto stored = nlohmann::json::parse(kLocobotGmmsJson);
  MotionModel m;
  m.name = "locobot";
  const char* keys[kNumMoveActions] = {"fwd", "left", "right"};
  const Vec3 commands[kNumMoveActions] = {{0.25, 0, 0}, {0, 0, deg2rad(10.0)}, {0, 0, -deg2rad(10.0)}};
  for (int a = 0; a < kNumMoveActions; ++a) {
    m.actions[a].command = commands[a];
    m.actions[a].actuation = convert(stored.at(std::string("actuation_noise_") + keys[a]), "locobot actuation");
    m.actions[a].odometry = convert(stored.at(std::string("sensor_noise_") + keys[a]), "locobot odometry");
  }
  return m;
}

}  // namespace ans::motion
