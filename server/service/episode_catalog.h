#pragma once
// Named episodes over a scene pool, shared by the server and its clients so that both know an episode from its
// (scene, episode index) alone: episode k of a scene starts where the k-th PointNav episode of that scene in the
// split's episodes.json.gz starts (its goal and geodesic distance kept), else at a seeded random navigable pose of
// the scene's largest region. Motion noise is seeded by (seed, scene index, k), so an episode replays the same on
// any environment slot of any server started with the same seed.
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "server/scene/episodes.h"
#include "server/sim/habitat_dataset.h"
#include "server/sim/scene_set.h"

namespace ans::service {

struct NamedEpisode {
  sim::EpisodeSpec spec;                    // id "<scene>:<k>"; goal set only when the file has one
  std::optional<double> geodesic_distance;  // start -> goal, metres (episodes.json.gz info)
  bool from_file = false;                   // false: a random start (no goal)
};

class EpisodeCatalog {
 public:
  // episodes_file may be empty or missing: every episode then has a random start.
  EpisodeCatalog(std::vector<sim::SceneEntry> scenes, const std::filesystem::path& episodes_file, std::uint64_t seed);
  // A split folder: DIR/manifest.json and, if present, DIR/episodes.json.gz. Throws ans::Error naming the folder.
  static EpisodeCatalog load(const std::filesystem::path& dir, std::uint64_t seed,
                             const sim::SceneModelOptions& options = {});
  // A dataset in habitat-lab's layout (sim::load_habitat_dataset, which skipped what cannot run): its scenes, and
  // episode k of a scene is the k-th of its episodes in the dataset's order, named "<scene>:<episode_id>" (or
  // "<scene>:<k>" when the file repeats an id). Server and eval client load the same files, so they agree on k.
  static EpisodeCatalog from_dataset(sim::Dataset dataset, std::uint64_t seed);

  const std::vector<sim::SceneEntry>& scenes() const { return scenes_; }
  std::vector<std::string> scene_ids() const;
  // Throws ans::Error naming the scene when it is not in the pool.
  const sim::SceneEntry& scene(const std::string& scene_id) const;
  std::size_t scene_index(const std::string& scene_id) const;
  // PointNav episodes the file holds for the scene (indices 0 .. n-1 are "named").
  std::size_t num_file_episodes(const std::string& scene_id) const;
  NamedEpisode episode(const std::string& scene_id, std::uint64_t k) const;
  std::uint64_t seed() const { return seed_; }

 private:
  std::vector<sim::SceneEntry> scenes_;
  std::vector<std::vector<scene::PointNavEpisode>> file_episodes_;  // per scene, file order
  std::uint64_t seed_;
  bool ids_from_file_ = false;  // from_dataset: episodes are named by the file's episode_id
  // from_dataset: per scene, per file episode, the model of its start's floor (multi-floor scenes)
  std::vector<std::vector<std::shared_ptr<const sim::SceneModel>>> file_models_;
};

}  // namespace ans::service
