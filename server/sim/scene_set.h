#pragma once
// The scenes and episodes a run uses: a generated split folder (DIR/manifest.json, optional DIR/episodes.json.gz
// in habitat's format) or one scene file, loaded into shared SceneModels; exploration episodes start where the
// PointNav episodes of the folder start (as the paper evaluates exploration), else at seeded random navigable
// poses of the scene's largest navigable region.
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "server/scene/episodes.h"
#include "server/sim/scene_model.h"
#include "server/sim/simulator.h"

namespace ans::sim {

struct SceneEntry {
  std::string id;
  std::filesystem::path file;
  std::string size_class;  // "small" | "large" | ... from the manifest; for a lone file by area (< 50 m2 small)
  std::shared_ptr<const SceneModel> model;
};

// dir: a folder with manifest.json (e.g. data/scenes/val; `ans scenes generate` or `ans scenes index`), or any folder
// of mesh files without one (mesh_folder.h: every file loaded, those that fail skipped with one line). Throws
// ans::Error naming the folder or file.
std::vector<SceneEntry> load_scene_folder(const std::filesystem::path& dir, const SceneModelOptions& options = {});
std::vector<SceneEntry> load_scene_file(const std::filesystem::path& file, const SceneModelOptions& options = {});

// per_scene episodes for every scene, ids "<scene_id>:<k>". Seeds are seed + global episode index; streams the
// global index (so any env runs any episode reproducibly). goals: keep the PointNav goals (for PointGoal runs).
std::vector<EpisodeSpec> make_episodes(const std::vector<SceneEntry>& scenes, int per_scene, uint64_t seed,
                                       const std::filesystem::path& episodes_file = {}, bool goals = false);

// A uniformly random navigable pose of the scene's largest navigable region.
Pose2 random_start(const SceneModel& scene, Rng& rng);

// Sets e's start pose (and, when asked and present, its goal) from a habitat PointNav episode, in the world frame.
void apply_pointnav_episode(const scene::PointNavEpisode& p, EpisodeSpec& e, bool with_goal);

}  // namespace ans::sim
