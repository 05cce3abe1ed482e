#include "server/service/episode_catalog.h"

#include <algorithm>
#include <memory>
#include <unordered_set>
#include <utility>

#include "common/error.h"

namespace ans::service {

namespace fs = std::filesystem;

EpisodeCatalog::EpisodeCatalog(std::vector<sim::SceneEntry> scenes, const fs::path& episodes_file,
                               std::uint64_t seed)
    : scenes_(std::move(scenes)), file_episodes_(scenes_.size()), seed_(seed) {
  require(!scenes_.empty(), "episodes: the scene pool is empty");
  for (std::size_t i = 0; i < scenes_.size(); ++i)
    for (std::size_t j = 0; j < i; ++j)
      require(scenes_[i].id != scenes_[j].id, "episodes: scene id '" + scenes_[i].id + "' appears twice");
  if (episodes_file.empty() || !fs::exists(episodes_file)) return;
  scene::EpisodeDataset dataset = scene::read_episodes(episodes_file);
  // Episodes name their scene by path (habitat keeps dataset-relative paths): match on the file name.
  for (scene::PointNavEpisode& e : dataset.episodes) {
    const std::string file = fs::path(e.scene_id).filename().string();
    for (std::size_t i = 0; i < scenes_.size(); ++i) {
      if (scenes_[i].file.filename().string() == file) {
        file_episodes_[i].push_back(std::move(e));
        break;
      }
    }
  }
}

EpisodeCatalog EpisodeCatalog::load(const fs::path& dir, std::uint64_t seed, const sim::SceneModelOptions& options) {
  return EpisodeCatalog(sim::load_scene_folder(dir, options), dir / "episodes.json.gz", seed);
}

EpisodeCatalog EpisodeCatalog::from_dataset(sim::Dataset dataset, std::uint64_t seed) {
  require(dataset.scene_of.size() == dataset.episodes.size() && dataset.pointnav.size() == dataset.episodes.size(),
          "episodes: a dataset without its episodes' scenes");
  EpisodeCatalog c(std::move(dataset.scenes), fs::path(), seed);
  c.file_models_.resize(c.scenes_.size());
  bool unique = true;
  std::vector<std::unordered_set<std::string>> ids(c.scenes_.size());  // HM3D train: ~10k episodes a scene
  for (std::size_t i = 0; i < dataset.episodes.size(); ++i) {
    const std::size_t si = dataset.scene_of[i];
    require(si < c.scenes_.size(), "episodes: episode " + dataset.episodes[i].id + " names a scene not in the pool");
    unique = ids[si].insert(dataset.pointnav[i].episode_id).second && unique;
    c.file_episodes_[si].push_back(std::move(dataset.pointnav[i]));
    c.file_models_[si].push_back(dataset.episodes[i].scene);  // the floor of its start
  }
  c.ids_from_file_ = unique;
  return c;
}

std::vector<std::string> EpisodeCatalog::scene_ids() const {
  std::vector<std::string> ids;
  ids.reserve(scenes_.size());
  for (const auto& s : scenes_) ids.push_back(s.id);
  return ids;
}

std::size_t EpisodeCatalog::scene_index(const std::string& scene_id) const {
  for (std::size_t i = 0; i < scenes_.size(); ++i)
    if (scenes_[i].id == scene_id) return i;
  throw Error("episodes: scene '" + scene_id + "' is not in the pool");
}

const sim::SceneEntry& EpisodeCatalog::scene(const std::string& scene_id) const {
  return scenes_[scene_index(scene_id)];
}

std::size_t EpisodeCatalog::num_file_episodes(const std::string& scene_id) const {
  return file_episodes_[scene_index(scene_id)].size();
}

NamedEpisode EpisodeCatalog::episode(const std::string& scene_id, std::uint64_t k) const {
  const std::size_t si = scene_index(scene_id);
  const sim::SceneEntry& s = scenes_[si];
  NamedEpisode out;
  sim::EpisodeSpec& e = out.spec;
  e.scene = s.model;
  e.id = s.id + ":" + std::to_string(k);
  e.stream = (static_cast<std::uint64_t>(si) << 40) ^ k;  // distinct per (scene, k) for 2^40 episodes a scene
  e.seed = seed_ + e.stream;  // per episode: the policy's randomness differs between episodes too
  if (k < file_episodes_[si].size()) {
    const scene::PointNavEpisode& p = file_episodes_[si][static_cast<std::size_t>(k)];
    sim::apply_pointnav_episode(p, e, /*with_goal=*/true);
    if (ids_from_file_) e.id = s.id + ":" + p.episode_id;
    if (!file_models_.empty()) e.scene = file_models_[si][static_cast<std::size_t>(k)];
    out.geodesic_distance = p.geodesic_distance;
    out.from_file = true;
  } else {
    Rng rng = make_rng(seed_ ^ 0x5354415254ull, e.stream);  // "START": its own stream, apart from the noise
    e.T_world_start = sim::random_start(*s.model, rng);
  }
  return out;
}

}  // namespace ans::service
