#include "server/motion/model.h"

#include <nlohmann/json.hpp>

#include "common/error.h"
#include "common/files.h"
#include "common/geometry.h"
#include "server/motion/bound_model.h"

namespace ans::motion {

namespace {
constexpr const char* kFormat = "ans.motion_model/1";

Vec3 default_command(Action a) {
  switch (a) {
    case Action::Forward: return {0.25, 0.0, 0.0};
    case Action::TurnLeft: return {0.0, 0.0, deg2rad(10.0)};
    case Action::TurnRight: return {0.0, 0.0, -deg2rad(10.0)};
    default: return {0.0, 0.0, 0.0};
  }
}

Gmm3 isotropic(const Vec3& mean, double sx, double sy, double st) {
  Gmm3 g;
  Gaussian3 c;
  c.mean = mean;
  c.cov = {sx * sx, 0, 0, 0, sy * sy, 0, 0, 0, st * st};
  g.components.push_back(c);
  g.finalize("ideal model");
  return g;
}
}  // namespace

MotionModel MotionModel::builtin(std::string_view name) {
  if (name == "locobot") return locobot_model();
  if (name == "ideal") {
    MotionModel m;
    m.name = "ideal";
    for (int a = 0; a < kNumMoveActions; ++a) {
      auto& am = m.actions[a];
      am.command = default_command(static_cast<Action>(a));
      am.actuation = isotropic(am.command, 0.002, 0.002, deg2rad(0.2));
      am.odometry = isotropic({0, 0, 0}, 0.002, 0.002, deg2rad(0.2));
    }
    return m;
  }
  throw Error("unknown built-in motion model '" + std::string(name) + "' (locobot, ideal)");
}

MotionModel MotionModel::resolve(const std::string& path_or_name) {
  if (std::filesystem::exists(path_or_name)) return load(path_or_name);
  if (path_or_name == "locobot" || path_or_name == "ideal") return builtin(path_or_name);
  throw Error("motion model '" + path_or_name + "': no such file and not a built-in model (locobot, ideal)");
}

MotionModel MotionModel::load(const std::filesystem::path& path) {
  const auto j = read_json_file(path);
  return from_json(j, path.string());
}

void MotionModel::save(const std::filesystem::path& path) const {
  validate();
  write_json_file(path, to_json());
}

MotionModel MotionModel::from_json(const nlohmann::json& j, const std::string& what) {
  require(j.is_object(), what + ": a motion model must be a JSON object");
  require(j.value("format", std::string()) == kFormat,
          what + ": \"format\" must be \"" + std::string(kFormat) + "\"");
  MotionModel m;
  m.name = j.value("name", std::string("unnamed"));
  require(j.contains("actions") && j["actions"].is_object(), what + ": missing object \"actions\"");
  for (int a = 0; a < kNumMoveActions; ++a) {
    const std::string an(action_name(static_cast<Action>(a)));
    require(j["actions"].contains(an), what + ": actions." + an + " is missing");
    const auto& ja = j["actions"][an];
    auto& am = m.actions[a];
    am.command = default_command(static_cast<Action>(a));
    if (ja.contains("command")) {
      require(ja["command"].is_array() && ja["command"].size() == 3, what + ": actions." + an + ".command must be [x, y, theta]");
      for (int i = 0; i < 3; ++i) am.command[i] = ja["command"][i].get<double>();
    }
    require(ja.contains("actuation") && ja.contains("odometry"), what + ": actions." + an + " needs actuation and odometry");
    am.actuation = Gmm3::from_json(ja["actuation"], what + ": actions." + an + ".actuation");
    am.odometry = Gmm3::from_json(ja["odometry"], what + ": actions." + an + ".odometry");
    if (ja.contains("fitted_on_steps")) {
      require(ja["fitted_on_steps"].is_number_integer() && ja["fitted_on_steps"].get<long long>() >= 0 &&
                  ja["fitted_on_steps"].get<long long>() <= 1000000000,
              what + ": actions." + an + ".fitted_on_steps must be an integer in [0, 1e9]");
      am.fitted_on_steps = ja["fitted_on_steps"].get<int>();
    }
    if (ja.contains("unseen_covariance")) {
      const auto& u = ja["unseen_covariance"];
      require(u.is_array() && u.size() == 3, what + ": actions." + an + ".unseen_covariance must be 3x3");
      for (int i = 0; i < 3; ++i) {
        require(u[i].is_array() && u[i].size() == 3 && u[i][0].is_number() && u[i][1].is_number() && u[i][2].is_number(),
                what + ": actions." + an + ".unseen_covariance must be 3x3 numbers");
        for (int k = 0; k < 3; ++k) am.unseen_cov[static_cast<size_t>(i * 3 + k)] = u[i][k].get<double>();
      }
    }
  }
  if (j.contains("effects")) {
    require(j["effects"].is_array(), what + ": \"effects\" must be an array");
    for (size_t i = 0; i < j["effects"].size(); ++i) {
      try {
        m.effects.push_back(Effect::from_json(j["effects"][i]));
      } catch (const Error& e) {
        throw Error(what + ": effects[" + std::to_string(i) + "]: " + e.what());
      }
    }
  }
  try {
    m.validate();
  } catch (const Error& e) {
    throw Error(what + ": " + e.what());
  }
  return m;
}

nlohmann::json MotionModel::to_json() const {
  nlohmann::json j;
  j["format"] = kFormat;
  j["name"] = name;
  j["frame"] = "increments in the robot frame before the step: x forward (m), y left (m), theta counter-clockwise (rad)";
  nlohmann::json acts;
  for (int a = 0; a < kNumMoveActions; ++a) {
    const auto& am = actions[a];
    auto& ja = acts[std::string(action_name(static_cast<Action>(a)))];
    ja = {{"command", {am.command[0], am.command[1], am.command[2]}},
          {"actuation", am.actuation.to_json()},
          {"odometry", am.odometry.to_json()}};
    if (am.fitted_on_steps > 0) ja["fitted_on_steps"] = am.fitted_on_steps;
    bool any = false;
    for (double v : am.unseen_cov) any |= v != 0.0;
    if (any)
      for (int i = 0; i < 3; ++i)
        ja["unseen_covariance"].push_back({am.unseen_cov[i * 3], am.unseen_cov[i * 3 + 1], am.unseen_cov[i * 3 + 2]});
  }
  j["actions"] = acts;
  j["effects"] = nlohmann::json::array();
  for (const auto& e : effects) j["effects"].push_back(e.to_json());
  return j;
}

void MotionModel::validate() const {
  int drifts = 0;
  for (int a = 0; a < kNumMoveActions; ++a) {
    for (double v : actions[a].command) require(std::isfinite(v), "model " + name + ": command is not finite");
    require(!actions[a].actuation.components.empty() && !actions[a].odometry.components.empty(),
            "model " + name + ": action " + std::string(action_name(static_cast<Action>(a))) + " has an empty mixture");
    require(actions[a].fitted_on_steps >= 0, "model " + name + ": fitted_on_steps must be >= 0");
    const Mat3& u = actions[a].unseen_cov;
    const std::string what = "model " + name + ": action " + std::string(action_name(static_cast<Action>(a))) + " unseen covariance";
    for (int i = 0; i < 3; ++i) {
      require(std::isfinite(u[i * 4]) && u[i * 4] >= 0.0, what + ": diagonal must be finite and >= 0");
      for (int k = 0; k < 3; ++k) {
        require(std::isfinite(u[i * 3 + k]) && std::abs(u[i * 3 + k] - u[k * 3 + i]) <= 1e-12 + 1e-9 * std::abs(u[i * 3 + k]),
                what + ": must be symmetric");
        require(u[i * 3 + k] * u[i * 3 + k] <= u[i * 4] * u[k * 4] * (1 + 1e-9) + 1e-300, what + ": not positive semi-definite");
      }
    }
  }
  std::array<int, 2 * kNumMoveActions> mixtures{};
  for (const auto& e : effects) {
    e.validate();
    if (e.kind == EffectKind::OdometryDrift) ++drifts;
    if (e.kind == EffectKind::Mixture)
      for (int a = 0; a < kNumMoveActions; ++a)
        if ((e.actions_mask >> a) & 1u) ++mixtures[a * 2 + (e.target == Target::Odometry)];
  }
  require(drifts <= 1, "model " + name + ": at most one odometry_drift effect");
  for (int c : mixtures) require(c <= 1, "model " + name + ": at most one mixture effect per action and target");
}


}  // namespace ans::motion
