#include "server/sim/habitat_dataset.h"

#include <fnmatch.h>

#include <algorithm>
#include <map>
#include <memory>

#include "common/error.h"
#include "common/log.h"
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

Dataset load_habitat_dataset(const DatasetConfig& c, const SceneModelOptions& options) {
  c.validate();
  const scene::EpisodeDataset split = read_split(c);
  Dataset out;
  auto skip = [&](const std::string& line) {
    require(!c.strict, "dataset: " + line);
    log::warn("dataset", "skipped: ", line);
    out.skipped.push_back(line);
  };
  std::map<std::string, std::shared_ptr<const SceneModel>> loaded;  // scene_id -> model (null: failed)
  std::size_t index = 0;
  for (const scene::PointNavEpisode& p : split.episodes) {
    if (c.max_episodes > 0 && out.episodes.size() >= c.max_episodes) break;
    const std::string name = habitat_scene_name(p.scene_id);
    if (!matches(c.scenes_filter, name)) continue;
    const std::string what = "episode " + p.episode_id + " of " + p.scene_id;
    auto it = loaded.find(p.scene_id);
    if (it == loaded.end()) {
      const fs::path file = resolve_scene_id(p.scene_id, c.scene_dir);
      std::shared_ptr<const SceneModel> model;
      if (!fs::is_regular_file(file)) {
        skip(what + ": scene file " + file.string() + " not found (scene_id resolved against " +
             c.scene_dir.string() + ")");
      } else {
        try {
          std::vector<SceneEntry> e = load_scene_file(file, options);
          e.front().id = name;
          model = e.front().model;
          out.scenes.push_back(std::move(e.front()));
        } catch (const Error& err) {
          skip(what + ": scene " + file.string() + " cannot be loaded: " + err.what());
        }
      }
      it = loaded.emplace(p.scene_id, model).first;
      if (!model) continue;
    } else if (!it->second) {
      skip(what + ": its scene could not be loaded (above)");
      continue;
    }
    EpisodeSpec e;
    e.scene = it->second;
    e.id = name + ":" + p.episode_id;
    e.seed = c.seed + index;
    e.stream = index;
    apply_pointnav_episode(p, e, c.goals);
    const nav::SceneMaps& maps = e.scene->maps();
    try {
      (void)maps.navigable_cell_near({e.T_world_start.x, e.T_world_start.y});
    } catch (const Error&) {
      skip(what + ": its start (" + std::to_string(e.T_world_start.x) + ", " + std::to_string(e.T_world_start.y) +
           ") is off the navigable area");
      continue;
    }
    if (c.goals && !e.goal) {
      skip(what + ": PointGoal needs a goal and it has none");
      continue;
    }
    out.episodes.push_back(std::move(e));
    out.pointnav.push_back(p);
    ++index;
  }
  require(!out.episodes.empty(), "dataset: no episode of " + c.episodes_file.string() + " can run (" +
                                     std::to_string(out.skipped.size()) + " skipped" +
                                     (c.scenes_filter.empty() ? "" : ", filter " + c.scenes_filter) + ")");
  return out;
}

}  // namespace ans::sim
