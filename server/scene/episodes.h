#pragma once
// PointNav episode datasets in habitat-lab's format (.json or .json.gz):
//   {"episodes": [{"episode_id": "0", "scene_id": "data/scene_datasets/gibson/Allensville.glb",
//     "start_position": [x, y, z], "start_rotation": [x, y, z, w], "goals": [{"position": [x, y, z], "radius": r}],
//     "info": {"geodesic_distance": d, ...}}, ...]}
// Positions are in habitat's frame (y up, the scene file's frame); rotations are quaternion coefficients
// [x, y, z, w] of the agent, which looks along its local -z. Fields this code does not model (shortest_paths,
// start_room, info.difficulty, ...) are kept and written back unchanged.
#include <Eigen/Core>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace ans::scene {

struct NavGoal {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // habitat frame
  std::optional<double> radius;                         // null in many habitat files
};

struct PointNavEpisode {
  std::string episode_id;
  std::string scene_id;
  Eigen::Vector3d start_position = Eigen::Vector3d::Zero();   // habitat frame (y up)
  Eigen::Vector4d start_rotation{0.0, 0.0, 0.0, 1.0};          // quaternion x, y, z, w
  std::vector<NavGoal> goals;
  std::optional<double> geodesic_distance;  // info.geodesic_distance, metres
  nlohmann::json info = nlohmann::json::object();   // the whole info object (geodesic_distance included)
  nlohmann::json extra = nlohmann::json::object();  // every other field of the episode, kept verbatim
};

struct EpisodeDataset {
  std::vector<PointNavEpisode> episodes;
  nlohmann::json extra = nlohmann::json::object();  // top-level fields besides "episodes"
};

// Throws ans::Error naming the file and the episode index for malformed episodes.
EpisodeDataset read_episodes(const std::filesystem::path& path);
EpisodeDataset parse_episodes(const nlohmann::json& j, const std::string& source);
void write_episodes(const std::filesystem::path& path, const EpisodeDataset& dataset);  // .gz -> gzip
nlohmann::json to_json(const EpisodeDataset& dataset);

// Frame conversions (see frames.h): habitat (y up) <-> ans world (z up).
Eigen::Vector3d habitat_to_world(const Eigen::Vector3d& p_habitat);
Eigen::Vector3d world_to_habitat(const Eigen::Vector3d& p_world);
// World heading theta (counter-clockwise from +x) of the agent's forward direction; for a pure yaw q about +y,
// theta = yaw + pi/2. Quaternions with roll/pitch are projected onto the floor.
double habitat_rotation_to_heading(const Eigen::Vector4d& q_xyzw);
Eigen::Vector4d heading_to_habitat_rotation(double theta);  // a pure yaw about +y, unit quaternion [x, y, z, w]

}  // namespace ans::scene
