// Your own meshes: `ans scenes index DIR` writes a manifest for any folder of meshes. Datasets in habitat-lab's
// layout: `ans scenes episodes` writes PointNav episodes for any scene files, so that a user's own mesh (a scan, a
// building model) becomes a dataset that `--dataset` runs (fixed exploration starts and PointGoal goals);
// `ans scenes check` lists what of a dataset cannot run here as its file says.
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "apps/ans/commands.h"
#include "apps/ans/dataset_options.h"
#include "common/error.h"
#include "common/rng.h"
#include "server/nav/episode_generation.h"
#include "server/scene/episodes.h"
#include "server/scene/loader.h"
#include "server/scene/manifest.h"
#include "server/sim/dataset_check.h"
#include "server/sim/habitat_dataset.h"
#include "server/sim/mesh_folder.h"
#include "server/sim/scene_set.h"

namespace ans::cli {
namespace {

namespace fs = std::filesystem;

struct EpisodesArgs {
  std::vector<std::string> scenes;  // files, or folders searched recursively for mesh files
  std::string scene_dir, out, difficulty = "any";
  int count = 50;
  std::uint64_t seed = 1;
  bool content = false;
};

// The named files, and the mesh files under the named folders (sorted, so the ids do not depend on the file system).
std::vector<fs::path> scene_files(const EpisodesArgs& a) {
  std::vector<fs::path> out;
  for (const std::string& s : a.scenes) {
    if (fs::is_directory(s)) {
      const std::vector<fs::path> found = sim::find_mesh_files(s);
      require(!found.empty(), "scenes episodes: " + s + " holds no mesh file");
      out.insert(out.end(), found.begin(), found.end());
    } else {
      require(fs::is_regular_file(s), "scenes episodes: " + s + " is neither a file nor a folder");
      out.emplace_back(s);
    }
  }
  return out;
}

void run_episodes(const EpisodesArgs& a) {
  require(fs::is_directory(a.scene_dir), "scenes episodes: --scene-dir " + a.scene_dir + " is not a folder");
  nav::EpisodeGenConfig config;
  config.episodes = a.count;
  config.difficulty = nav::parse_difficulty(a.difficulty);
  config.validate();
  const fs::path root = fs::weakly_canonical(a.scene_dir);
  scene::EpisodeDataset all;
  std::map<std::string, scene::EpisodeDataset> per_scene;  // content/<name>.json.gz
  std::size_t used = 0, failed = 0;
  const std::vector<fs::path> files = scene_files(a);
  for (std::size_t i = 0; i < files.size(); ++i) {
    const fs::path file = fs::weakly_canonical(files[i]);
    const fs::path rel = file.lexically_relative(root);
    require(!rel.empty() && *rel.begin() != "..",
            "scenes episodes: " + files[i].string() + " is not under --scene-dir " + a.scene_dir +
                " (scene_id is written relative to it, as habitat's SCENES_DIR)");
    const std::string scene_id = rel.generic_string();
    std::vector<sim::SceneEntry> entry;
    try {
      entry = sim::load_scene_file(file);  // as --dataset loads it: y-up metres (glTF, habitat)
    } catch (const Error& e) {
      std::printf("skipped %s: %s\n", scene_id.c_str(), e.what());
      ++failed;
      continue;
    }
    Rng rng = make_rng(a.seed, i);
    std::vector<scene::PointNavEpisode> eps =
        nav::generate_pointnav_episodes(entry.front().model->maps(), scene_id, config, rng);
    std::printf("%s: %zu episodes, explorable %.1f m2 (%s)\n", scene_id.c_str(), eps.size(),
                nav::largest_component_area_m2(entry.front().model->maps()), entry.front().size_class.c_str());
    if (eps.empty()) continue;
    ++used;
    for (scene::PointNavEpisode& e : eps) {
      e.episode_id = std::to_string(all.episodes.size());
      per_scene[sim::habitat_scene_name(scene_id)].episodes.push_back(e);
      all.episodes.push_back(std::move(e));
    }
  }
  require(!all.episodes.empty(), "scenes episodes: no episode could be made (" + std::to_string(failed) +
                                     " of " + std::to_string(files.size()) + " scenes could not be loaded)");
  const fs::path out(a.out);
  if (!out.parent_path().empty()) fs::create_directories(out.parent_path());
  if (!a.content) {
    scene::write_episodes(out, all);
  } else {  // the MP3D / HM3D layout: an empty split file, one file per scene in content/ beside it
    scene::write_episodes(out, scene::EpisodeDataset{});
    fs::create_directories(out.parent_path() / "content");
    for (const auto& [name, d] : per_scene) scene::write_episodes(out.parent_path() / "content" / (name + ".json.gz"), d);
  }
  std::printf("wrote %zu episodes over %zu scenes to %s%s (%zu skipped)\n", all.episodes.size(), used,
              out.string().c_str(), a.content ? " and content/" : "", failed);
}

struct IndexArgs {
  std::string dir, up_axis = "y";
  double unit_scale = 1.0;
};

void run_index(const IndexArgs& a) {
  const fs::path manifest = fs::path(a.dir) / "manifest.json";
  require(!fs::exists(manifest), "scenes index: " + manifest.string() + " exists already (a generated split or an "
                                 "earlier index); remove it to index the folder anew");
  sim::SceneModelOptions o;
  o.load.up_axis = scene::parse_up_axis(a.up_axis);
  o.load.unit_scale = a.unit_scale;
  const sim::FolderIndex index = sim::index_mesh_folder(a.dir, o);
  for (const std::string& line : index.skipped) std::printf("%s\n", line.c_str());
  for (const nlohmann::json& e : index.manifest.scenes)
    std::printf("%s: %s, %zu triangles, explorable %.1f m2, %zu floors\n", e["scene_id"].get<std::string>().c_str(),
                e["size_class"].get<std::string>().c_str(), e["triangles"].get<std::size_t>(),
                e["explorable_m2"].get<double>(), e["floors"].size());
  scene::write_manifest(manifest, index.manifest);
  std::printf("wrote %s: %zu scenes, %zu skipped\n", manifest.string().c_str(), index.manifest.scenes.size(),
              index.skipped.size());
}

struct CheckArgs {
  DatasetOptions data;
  double tolerance = 0.10;
};

// Exit status 1 when a problem was found (for scripts), after listing them all.
void run_check(const CheckArgs& a) {
  require(a.data.given(), "scenes check: --dataset FILE (with --scene-dir) is required");
  const sim::DatasetCheck c = sim::check_habitat_dataset(a.data.config("scenes check", 1), a.tolerance);
  for (const std::string& p : c.problems) std::printf("problem: %s\n", p.c_str());
  std::printf("checked %zu episodes of %s: %zu can start, %zu problems; %zu geodesic distances compared, the "
              "largest gap %.1f%%\n",
              c.episodes, a.data.dataset.c_str(), c.runnable, c.problems.size(), c.geodesic_checked,
              100.0 * c.worst_geodesic_gap);
  std::fflush(stdout);
  if (!c.problems.empty()) throw Error("scenes check: " + std::to_string(c.problems.size()) + " problems in " +
                                       a.data.dataset + " (listed above)");
}

}  // namespace

void add_scenes_episodes_command(CLI::App& scenes) {
  auto args = std::make_shared<EpisodesArgs>();
  auto* cmd = scenes.add_subcommand(
      "episodes", "Write PointNav episodes in habitat-lab's format for any scene files (a dataset for --dataset)");
  cmd->add_option("--scenes", args->scenes, "scene files, or folders searched recursively for mesh files")
      ->required();
  cmd->add_option("--scene-dir", args->scene_dir,
                  "the folder scene_id is written relative to (habitat's data/scene_datasets)")
      ->required();
  cmd->add_option("--out", args->out, "the split file, e.g. data/datasets/pointnav/mine/v1/val/val.json.gz")
      ->required();
  cmd->add_option("--count", args->count, "episodes per scene (fewer where the scene is too small)")
      ->capture_default_str();
  cmd->add_option("--difficulty", args->difficulty, "any|easy|medium|hard (geodesic distance ranges), hard-gedr (geodesic / euclidean >= 2), "
                  "hard-dist (geodesic > 10 m): the ANS paper's harder PointGoal splits (server/nav)")
      ->capture_default_str();
  cmd->add_option("--seed", args->seed, "episode seed")->capture_default_str();
  cmd->add_flag("--content", args->content,
                "the MP3D / HM3D layout: an empty split file and content/<scene>.json.gz per scene");
  cmd->callback([args] { run_episodes(*args); });

  auto index = std::make_shared<IndexArgs>();
  auto* idx = scenes.add_subcommand("index", "Write DIR/manifest.json for any folder of mesh files (searched "
                                             "recursively): ids, size classes, areas, floors; --scenes DIR then uses it");
  idx->add_option("dir", index->dir, "the folder")->required();
  idx->add_option("--up", index->up_axis, "the files' up axis: y (glTF, habitat) or z")->capture_default_str();
  idx->add_option("--scale", index->unit_scale, "the files' units in metres")->capture_default_str();
  idx->callback([index] { run_index(*index); });

  auto check = std::make_shared<CheckArgs>();
  auto* chk = scenes.add_subcommand("check", "List the episodes of a habitat-layout dataset that cannot run as its "
                                             "file says (exit status 1 when there are any)");
  check->data.add_to(*chk);
  chk->add_option("--tolerance", check->tolerance,
                  "relative geodesic-distance difference (ours against the file's info) that counts as a problem")
      ->capture_default_str();
  chk->callback([check] { run_check(*check); });
}

}  // namespace ans::cli
