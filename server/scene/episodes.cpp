#include "server/scene/episodes.h"

#include <Eigen/Geometry>
#include <cmath>

#include "common/error.h"
#include "common/files.h"
#include "common/geometry.h"
#include "server/scene/frames.h"

namespace ans::scene {

namespace {

struct Ctx {
  const std::string& source;
  size_t index;
  [[noreturn]] void fail(const std::string& what) const {
    throw Error("episodes " + source + ": episode " + std::to_string(index) + ": " + what);
  }
};

template <int N>
Eigen::Matrix<double, N, 1> vec(const nlohmann::json& j, const char* name, const Ctx& ctx) {
  if (!j.is_array() || j.size() != N)
    ctx.fail(std::string(name) + " must be an array of " + std::to_string(N) + " numbers");
  Eigen::Matrix<double, N, 1> v;
  for (int k = 0; k < N; ++k) {
    if (!j[k].is_number()) ctx.fail(std::string(name) + " must be an array of " + std::to_string(N) + " numbers");
    v[k] = j[k].get<double>();
    if (!std::isfinite(v[k])) ctx.fail(std::string(name) + " has a non-finite value");
  }
  return v;
}

const nlohmann::json& field(const nlohmann::json& e, const char* name, const Ctx& ctx) {
  auto it = e.find(name);
  if (it == e.end()) ctx.fail(std::string("missing ") + name);
  return *it;
}

std::string id_string(const nlohmann::json& j, const Ctx& ctx) {
  if (j.is_string()) return j.get<std::string>();
  if (j.is_number_integer()) return std::to_string(j.get<int64_t>());
  ctx.fail("episode_id must be a string or an integer");
}

nlohmann::json arr(const Eigen::VectorXd& v) {
  nlohmann::json a = nlohmann::json::array();
  for (Eigen::Index k = 0; k < v.size(); ++k) a.push_back(v[k]);
  return a;
}

}  // namespace

EpisodeDataset parse_episodes(const nlohmann::json& j, const std::string& source) {
  require(j.is_object() && j.contains("episodes") && j["episodes"].is_array(),
          "episodes " + source + ": expected an object with an \"episodes\" array");
  EpisodeDataset ds;
  for (auto it = j.begin(); it != j.end(); ++it)
    if (it.key() != "episodes") ds.extra[it.key()] = it.value();
  const auto& eps = j["episodes"];
  ds.episodes.reserve(eps.size());
  for (size_t i = 0; i < eps.size(); ++i) {
    const Ctx ctx{source, i};
    const auto& e = eps[i];
    if (!e.is_object()) ctx.fail("not an object");
    PointNavEpisode ep;
    ep.episode_id = id_string(field(e, "episode_id", ctx), ctx);
    const auto& sid = field(e, "scene_id", ctx);
    if (!sid.is_string()) ctx.fail("scene_id must be a string");
    ep.scene_id = sid.get<std::string>();
    ep.start_position = vec<3>(field(e, "start_position", ctx), "start_position", ctx);
    ep.start_rotation = vec<4>(field(e, "start_rotation", ctx), "start_rotation", ctx);
    if (ep.start_rotation.norm() < 1e-6) ctx.fail("start_rotation is not a rotation (zero quaternion)");
    const auto& goals = field(e, "goals", ctx);
    if (!goals.is_array() || goals.empty()) ctx.fail("goals must be a non-empty array");
    for (const auto& g : goals) {
      if (!g.is_object()) ctx.fail("a goal is not an object");
      NavGoal goal;
      goal.position = vec<3>(field(g, "position", ctx), "goals[].position", ctx);
      if (g.contains("radius") && !g["radius"].is_null()) {
        if (!g["radius"].is_number()) ctx.fail("goals[].radius must be a number or null");
        goal.radius = g["radius"].get<double>();
      }
      ep.goals.push_back(goal);
    }
    if (e.contains("info") && !e["info"].is_null()) {
      if (!e["info"].is_object()) ctx.fail("info must be an object");
      ep.info = e["info"];
      if (ep.info.contains("geodesic_distance") && ep.info["geodesic_distance"].is_number())
        ep.geodesic_distance = ep.info["geodesic_distance"].get<double>();
    }
    for (auto f = e.begin(); f != e.end(); ++f) {
      const std::string& k = f.key();
      if (k != "episode_id" && k != "scene_id" && k != "start_position" && k != "start_rotation" && k != "goals" &&
          k != "info")
        ep.extra[k] = f.value();
    }
    ds.episodes.push_back(std::move(ep));
  }
  return ds;
}

EpisodeDataset read_episodes(const std::filesystem::path& path) {
  return parse_episodes(read_json_file(path), path.string());
}

nlohmann::json to_json(const EpisodeDataset& ds) {
  nlohmann::json j = ds.extra.is_object() ? ds.extra : nlohmann::json::object();
  nlohmann::json eps = nlohmann::json::array();
  for (const PointNavEpisode& ep : ds.episodes) {
    nlohmann::json e = ep.extra.is_object() ? ep.extra : nlohmann::json::object();
    e["episode_id"] = ep.episode_id;
    e["scene_id"] = ep.scene_id;
    e["start_position"] = arr(ep.start_position);
    e["start_rotation"] = arr(ep.start_rotation);
    nlohmann::json goals = nlohmann::json::array();
    for (const NavGoal& g : ep.goals) {
      nlohmann::json gj = {{"position", arr(g.position)}};
      gj["radius"] = g.radius ? nlohmann::json(*g.radius) : nlohmann::json(nullptr);
      goals.push_back(gj);
    }
    e["goals"] = goals;
    nlohmann::json info = ep.info.is_object() ? ep.info : nlohmann::json::object();
    if (ep.geodesic_distance) info["geodesic_distance"] = *ep.geodesic_distance;
    e["info"] = info;
    eps.push_back(std::move(e));
  }
  j["episodes"] = std::move(eps);
  return j;
}

void write_episodes(const std::filesystem::path& path, const EpisodeDataset& ds) {
  write_json_file(path, to_json(ds), -1);
}

Eigen::Vector3d habitat_to_world(const Eigen::Vector3d& p) { return y_up_to_world(p); }
Eigen::Vector3d world_to_habitat(const Eigen::Vector3d& p) { return world_to_y_up(p); }

double habitat_rotation_to_heading(const Eigen::Vector4d& q_xyzw) {
  const Eigen::Quaterniond q(q_xyzw[3], q_xyzw[0], q_xyzw[1], q_xyzw[2]);  // Eigen's constructor takes w first
  const Eigen::Vector3d forward_world = y_up_to_world(Eigen::Vector3d(q.normalized() * Eigen::Vector3d(0, 0, -1)));
  return std::atan2(forward_world.y(), forward_world.x());
}

Eigen::Vector4d heading_to_habitat_rotation(double theta) {
  const double yaw = wrap_angle(theta - kPi / 2);
  return {0.0, std::sin(yaw / 2), 0.0, std::cos(yaw / 2)};
}

}  // namespace ans::scene
