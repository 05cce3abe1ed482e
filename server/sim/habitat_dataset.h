#pragma once
// A PointNav dataset in habitat-lab's layout, as habitat's DATA_PATH + SCENES_DIR name it:
//   Gibson: every episode in the split file (data/datasets/pointnav/gibson/v1/val/val.json.gz);
//   MP3D / HM3D: an empty split file beside content/<scene>.json.gz, one file per scene.
// `scene_id` is resolved against the scene dir, also when written with the "data/scene_datasets/" prefix (as habitat
// writes it). Exploration episodes start where the dataset's start; PointGoal takes their goals. Episodes that
// cannot run (scene file missing or unreadable, start off the navigable area, no goal for PointGoal) are skipped
// with one line each, or refused with `strict`. Multi-floor scenes: each episode runs on the floor of its start
// (maps and ground truth of that floor; the mesh is loaded once).
#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

#include "server/scene/episodes.h"
#include "server/sim/scene_set.h"

namespace ans::sim {

struct DatasetConfig {
  std::filesystem::path episodes_file;  // the split file (.json / .json.gz)
  std::filesystem::path scene_dir;      // habitat's SCENES_DIR (data/scene_datasets)
  std::size_t max_episodes = 0;         // the first N that can run; 0 = all
  std::string scenes_filter;            // glob on scene ids (the scene file's stem); "" = all
  bool goals = false;                   // PointGoal: keep the goals, skip episodes without one
  bool strict = false;                  // a bad episode is an error instead of a skipped line
  std::uint64_t seed = 1;               // policy and noise seeds follow seed + episode index
  void validate() const;                // throws ans::Error
};

struct Dataset {
  std::vector<SceneEntry> scenes;       // the scenes the episodes use, each loaded once (its first floor's model)
  std::vector<EpisodeSpec> episodes;    // in the dataset's order; ids "<scene>:<episode_id>"
  std::vector<scene::PointNavEpisode> pointnav;  // the file's record of each of `episodes`
  std::vector<std::size_t> scene_of;    // per episode: its scene in `scenes` (its spec.scene may be another floor's
                                        // model of that scene: a start on an upper floor)
  std::vector<std::string> skipped;     // one line per episode that cannot run
};

// Throws ans::Error naming the file for an unreadable split file or content folder, and, with strict, the first
// bad episode.
Dataset load_habitat_dataset(const DatasetConfig& config, const SceneModelOptions& options = {});

// The scene's name as ids, filters and content/ files use it: the file name without its mesh extension
// ("hm3d/val/00800-TEEsavR23oF/TEEsavR23oF.basis.glb" -> "TEEsavR23oF").
std::string habitat_scene_name(const std::string& scene_id);

// The scene files the dataset's episodes name (that pass the filter), in first-use order, each once; files that do
// not exist are left out. Loads no mesh (for `ans bench render --dataset`).
std::vector<std::filesystem::path> habitat_scene_files(const DatasetConfig& config);

// scene_id -> the scene file under scene_dir (absolute ids as given; "data/scene_datasets/" stripped when that is
// what makes it exist). Returns the first candidate when none exists.
std::filesystem::path resolve_scene_id(const std::string& scene_id, const std::filesystem::path& scene_dir);

}  // namespace ans::sim
