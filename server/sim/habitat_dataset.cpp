#include "server/sim/habitat_dataset.h"

#include <fnmatch.h>

#include <algorithm>
#include <map>
#include <set>
#include <cmath>
#include <memory>
#include <optional>

#include "common/error.h"
#include "common/log.h"
#include "server/nav/floor.h"
#include "server/scene/episodes.h"

namespace ans::sim {

namespace fs = std::filesystem;

namespace {

constexpr const char* kHabitatScenesPrefix = "data/scene_datasets/";

}  // namespace

std::string habitat_scene_name(const std::string& scene_id) {
  std::string name = fs::path(scene_id).filename().string();
  for (const char* ext : {".basis.glb", ".glb", ".gltf", ".obj", ".ply", ".fbx", ".ifc"}) {
    const std::string e(ext);
    if (name.size() > e.size() && name.compare(name.size() - e.size(), e.size(), e) == 0) {
      name.resize(name.size() - e.size());
      break;
    }
  }
  return name;
}

namespace {

bool navigable_at(const SceneModel& m, const Eigen::Vector3d& start) {
  try {
    (void)m.maps().navigable_cell_near({start.x(), start.y()});
    return true;
  } catch (const Error&) {
    return false;
  }
}

// The floor an episode starts on (habitat's starts lie on the floor): a floor already built within 0.5 m below the
// start where it is navigable, else the floor under the start, built now (multi-floor MP3D / HM3D houses; maps
// and ground truth are per floor). Null, with `why`, when the start is on no navigable floor.
std::shared_ptr<const SceneModel> floor_of_start(std::vector<std::shared_ptr<const SceneModel>>& floors,
                                                 const fs::path& file, const Eigen::Vector3d& start,
                                                 const SceneModelOptions& options, std::string& why) {
  for (const auto& m : floors)
    if (std::abs(start.z() - m->floor_z()) <= 0.5 && navigable_at(*m, start)) return m;
  const nav::FloorQuery query{Eigen::Vector2d(start.x(), start.y()), start.z()};
  double z = 0.0;
  try {
    z = nav::find_floor_height(floors.front()->mesh(), query, options.nav.floor);
  } catch (const Error&) {
    why = "is off the navigable area (there is no floor under it)";
    return nullptr;
  }
  for (const auto& m : floors) {
    if (std::abs(m->floor_z() - z) > 0.05) continue;
    why = "is off the navigable area (floor z " + std::to_string(m->floor_z()) + ")";
    return nullptr;
  }
  floors.push_back(SceneModel::other_floor(*floors.front(), file, query));
  log::info("dataset", file.string(), ": floor z ", floors.back()->floor_z(), " (", floors.size(), " floors so far)");
  if (navigable_at(*floors.back(), start)) return floors.back();
  why = "is off the navigable area (floor z " + std::to_string(floors.back()->floor_z()) + ")";
  return nullptr;
}

bool matches(const std::string& glob, const std::string& name) {
  return glob.empty() || ::fnmatch(glob.c_str(), name.c_str(), 0) == 0;
}

// The split file's episodes, or (MP3D / HM3D layout: none in it) those of content/*.json[.gz] beside it whose scene
// passes the filter.
scene::EpisodeDataset read_split(const DatasetConfig& c) {
  scene::EpisodeDataset split = scene::read_episodes(c.episodes_file);
  if (!split.episodes.empty()) return split;
  const fs::path content = c.episodes_file.parent_path() / "content";
  require(fs::is_directory(content), "dataset: " + c.episodes_file.string() + " has no episodes and no content/ " +
                                         "folder beside it (the MP3D / HM3D layout)");
  std::vector<fs::path> files;
  for (const auto& entry : fs::directory_iterator(content)) {
    const std::string n = entry.path().filename().string();
    const bool episodes_file = n.size() > 5 && (n.ends_with(".json.gz") || n.ends_with(".json"));
    if (entry.is_regular_file() && episodes_file) files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end());
  for (const fs::path& f : files) {
    std::string stem = f.filename().string();
    stem = stem.substr(0, stem.find(".json"));
    if (!matches(c.scenes_filter, stem)) continue;
    scene::EpisodeDataset part = scene::read_episodes(f);
    for (auto& e : part.episodes) split.episodes.push_back(std::move(e));
  }
  return split;
}

}  // namespace

void DatasetConfig::validate() const {
  require(!episodes_file.empty(), "dataset: --dataset names no file");
  require(fs::is_regular_file(episodes_file), "dataset: " + episodes_file.string() + " does not exist");
  require(fs::is_directory(scene_dir), "dataset: --scene-dir " + scene_dir.string() + " is not a folder");
}

fs::path resolve_scene_id(const std::string& scene_id, const fs::path& scene_dir) {
  std::vector<fs::path> candidates;
  const fs::path id(scene_id);
  if (id.is_absolute()) candidates.push_back(id);
  candidates.push_back(scene_dir / id);
  if (scene_id.rfind(kHabitatScenesPrefix, 0) == 0)
    candidates.push_back(scene_dir / scene_id.substr(std::string(kHabitatScenesPrefix).size()));
  for (const fs::path& p : candidates)
    if (fs::is_regular_file(p)) return p;
  return candidates.back();
}

std::vector<fs::path> habitat_scene_files(const DatasetConfig& c) {
  c.validate();
  std::vector<fs::path> out;
  std::set<std::string> seen;
  for (const scene::PointNavEpisode& p : read_split(c).episodes) {
    if (!matches(c.scenes_filter, habitat_scene_name(p.scene_id)) || !seen.insert(p.scene_id).second) continue;
    const fs::path file = resolve_scene_id(p.scene_id, c.scene_dir);
    if (fs::is_regular_file(file)) out.push_back(file);
  }
  return out;
}

Dataset load_habitat_dataset(const DatasetConfig& c, const SceneModelOptions& options) {
  c.validate();
  const scene::EpisodeDataset split = read_split(c);
  Dataset out;
  auto skip = [&](const std::string& line) {
    require(!c.strict, "dataset: " + line);
    log::warn("dataset", "skipped: ", line);
    out.skipped.push_back(line);
  };
  struct Loaded {
    std::size_t scene = 0;  // index into out.scenes
    fs::path file;
    std::vector<std::shared_ptr<const SceneModel>> floors;  // the first as loaded, others as episodes need them
  };
  std::map<std::string, std::optional<Loaded>> loaded;  // scene_id -> its floors (nullopt: failed to load)
  std::size_t index = 0;
  for (const scene::PointNavEpisode& p : split.episodes) {
    if (c.max_episodes > 0 && out.episodes.size() >= c.max_episodes) break;
    const std::string name = habitat_scene_name(p.scene_id);
    if (!matches(c.scenes_filter, name)) continue;
    const std::string what = "episode " + p.episode_id + " of " + p.scene_id;
    auto it = loaded.find(p.scene_id);
    if (it == loaded.end()) {
      const fs::path file = resolve_scene_id(p.scene_id, c.scene_dir);
      std::optional<Loaded> l;
      if (!fs::is_regular_file(file)) {
        skip(what + ": scene file " + file.string() + " not found (scene_id resolved against " +
             c.scene_dir.string() + ")");
      } else {
        try {
          std::vector<SceneEntry> e = load_scene_file(file, options);
          e.front().id = name;
          l = Loaded{out.scenes.size(), file, {e.front().model}};
          out.scenes.push_back(std::move(e.front()));
        } catch (const Error& err) {
          skip(what + ": scene " + file.string() + " cannot be loaded: " + err.what());
        }
      }
      it = loaded.emplace(p.scene_id, std::move(l)).first;
      if (!it->second) continue;
    } else if (!it->second) {
      skip(what + ": its scene could not be loaded (above)");
      continue;
    }
    Loaded& scene = *it->second;
    EpisodeSpec e;
    e.id = name + ":" + p.episode_id;
    e.seed = c.seed + index;
    e.stream = index;
    apply_pointnav_episode(p, e, c.goals);
    const Eigen::Vector3d start = scene::habitat_to_world(p.start_position);
    std::string why;
    e.scene = floor_of_start(scene.floors, scene.file, start, options, why);
    if (!e.scene) {
      skip(what + ": its start (" + std::to_string(start.x()) + ", " + std::to_string(start.y()) + ", z " +
           std::to_string(start.z()) + ") " + why);
      continue;
    }
    if (c.goals && !e.goal) {
      skip(what + ": PointGoal needs a goal and it has none");
      continue;
    }
    out.episodes.push_back(std::move(e));
    out.pointnav.push_back(p);
    out.scene_of.push_back(scene.scene);
    ++index;
  }
  require(!out.episodes.empty(), "dataset: no episode of " + c.episodes_file.string() + " can run (" +
                                     std::to_string(out.skipped.size()) + " skipped" +
                                     (c.scenes_filter.empty() ? "" : ", filter " + c.scenes_filter) + ")");
  return out;
}

}  // namespace ans::sim
