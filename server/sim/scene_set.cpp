#include "server/sim/scene_set.h"

#include <algorithm>
#include <map>

#include "common/error.h"
#include "common/log.h"
#include "server/scene/episodes.h"
#include "server/scene/loader.h"
#include "server/scene/manifest.h"
#include "server/sim/mesh_folder.h"

namespace ans::sim {

namespace fs = std::filesystem;

std::vector<SceneEntry> load_scene_folder(const fs::path& dir, const SceneModelOptions& options) {
  const fs::path manifest_path = dir / "manifest.json";
  if (!fs::exists(manifest_path)) {  // any folder of meshes (mesh_folder.h); `ans scenes index` writes a manifest
    log::info("scenes", dir.string(), " has no manifest.json: loading every mesh file under it");
    return index_mesh_folder(dir, options).scenes;
  }
  const scene::Manifest manifest = scene::read_manifest(manifest_path);
  require(!manifest.scenes.empty(), "scenes: " + manifest_path.string() + " lists no scenes");
  std::vector<SceneEntry> out;
  for (const auto& entry : manifest.scenes) {
    SceneEntry s;
    s.id = entry.at("scene_id").get<std::string>();
    s.file = dir / entry.at("file").get<std::string>();
    s.size_class = entry.value("size_class", std::string("unknown"));
    SceneModelOptions o = options;
    // Generated scenes are glb (glTF is y-up); an indexed folder says how each file was read.
    o.load.up_axis = scene::UpAxis::Y;
    try {
      if (entry.contains("up_axis")) o.load.up_axis = scene::parse_up_axis(entry.at("up_axis").get<std::string>());
      if (entry.contains("unit_scale")) o.load.unit_scale = entry.at("unit_scale").get<double>();
    } catch (const nlohmann::json::exception&) {
      throw Error("manifest " + manifest_path.string() + ": scene " + s.id + ": up_axis must be \"y\" or \"z\" and "
                  "unit_scale a number");
    }
    s.model = SceneModel::load(s.file, o);
    log::info("sim", "scene ", s.id, " (", s.size_class, "): navigable ", s.model->maps().navigable_area_m2(), " m2");
    out.push_back(std::move(s));
  }
  return out;
}

std::vector<SceneEntry> load_scene_file(const fs::path& file, const SceneModelOptions& options) {
  SceneEntry s;
  s.id = file.stem().string();
  s.file = file;
  s.model = SceneModel::load(file, options);
  int64_t largest = 0;
  for (int64_t c : s.model->maps().component_cells) largest = std::max(largest, c);
  s.size_class = static_cast<double>(largest) * s.model->spec().cell_area_m2() < 50.0 ? "small" : "large";
  return {std::move(s)};
}

Pose2 random_start(const SceneModel& scene, Rng& rng) {
  const nav::SceneMaps& maps = scene.maps();
  require(!maps.component_cells.empty(), "scene " + scene.id() + ": no navigable area for a start pose");
  const auto largest = static_cast<int32_t>(
      std::max_element(maps.component_cells.begin(), maps.component_cells.end()) - maps.component_cells.begin());
  // The k-th cell of the largest component, k uniform; cells at least 2 cells from its border are preferred by
  // re-drawing a few times, so the start is not squeezed against a wall.
  std::uniform_int_distribution<int64_t> pick(0, maps.component_cells[static_cast<size_t>(largest)] - 1);
  std::uniform_real_distribution<double> heading(-kPi, kPi);
  Eigen::Vector2d best{0, 0};
  for (int attempt = 0; attempt < 8; ++attempt) {
    int64_t k = pick(rng);
    for (int64_t i = 0; i < maps.spec.size(); ++i) {
      if (maps.component.data[static_cast<size_t>(i)] != largest || k-- > 0) continue;
      const int ix = static_cast<int>(i % maps.spec.width), iy = static_cast<int>(i / maps.spec.width);
      best = maps.spec.center_of(ix, iy);
      break;
    }
    if (scene.collision().signed_distance(best.x(), best.y()) >= 2 * maps.spec.cell_m) break;
  }
  return {best.x(), best.y(), heading(rng)};
}

void apply_pointnav_episode(const scene::PointNavEpisode& p, EpisodeSpec& e, bool with_goal) {
  const Eigen::Vector3d w = scene::habitat_to_world(p.start_position);
  e.T_world_start = {w.x(), w.y(), scene::habitat_rotation_to_heading(p.start_rotation)};
  if (with_goal && !p.goals.empty()) {
    const Eigen::Vector3d g = scene::habitat_to_world(p.goals.front().position);
    e.goal = Eigen::Vector2d(g.x(), g.y());
  }
}

std::vector<EpisodeSpec> make_episodes(const std::vector<SceneEntry>& scenes, int per_scene, uint64_t seed,
                                       const fs::path& episodes_file, bool goals) {
  require(per_scene >= 1, "episodes: need at least one episode per scene");
  std::map<std::string, std::vector<const scene::PointNavEpisode*>> by_file;
  scene::EpisodeDataset dataset;
  if (!episodes_file.empty() && fs::exists(episodes_file)) {
    dataset = scene::read_episodes(episodes_file);
    for (const auto& e : dataset.episodes) by_file[fs::path(e.scene_id).filename().string()].push_back(&e);
  }
  std::vector<EpisodeSpec> out;
  for (const SceneEntry& s : scenes) {
    const auto it = by_file.find(s.file.filename().string());
    Rng rng = make_rng(seed, 0x53544152u + out.size());
    for (int k = 0; k < per_scene; ++k) {
      EpisodeSpec e;
      e.scene = s.model;
      e.id = s.id + ":" + std::to_string(k);
      e.seed = seed + out.size();
      e.stream = out.size();
      if (it != by_file.end() && k < static_cast<int>(it->second.size())) {
        apply_pointnav_episode(*it->second[static_cast<size_t>(k)], e, goals);
      } else {
        if (goals) {
          const std::string where =
              episodes_file.empty() ? "there is no episodes file for it (a lone mesh has none)"
              : !fs::exists(episodes_file)
                  ? episodes_file.string() + " does not exist"
                  : episodes_file.string() + " has " +
                        std::to_string(it == by_file.end() ? 0 : it->second.size()) + " for it";
          throw Error("episodes: PointGoal needs " + std::to_string(per_scene) + " episodes with goals of scene " +
                      s.id + ", but " + where +
                      "; exploration (no --policy pointgoal) starts at random navigable poses instead");
        }
        e.T_world_start = random_start(*s.model, rng);
      }
      out.push_back(std::move(e));
    }
  }
  return out;
}

}  // namespace ans::sim
