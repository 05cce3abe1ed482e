// `ans scenes generate` (procedural datasets per split) and `ans scenes info` (inspect any mesh file); `ans scenes
// episodes|check` are in cmd_scenes_dataset.cpp.
#include <cstdio>
#include <filesystem>
#include <map>
#include <set>
#include <string>

#include "apps/ans/commands.h"
#include "common/error.h"
#include "server/nav/episode_generation.h"
#include "server/nav/floor.h"
#include "server/scene/exporter.h"
#include "server/scene/generator.h"
#include "server/scene/loader.h"
#include "server/scene/manifest.h"
#include "server/scene/random.h"

namespace ans::cli {

namespace {

namespace fs = std::filesystem;
using namespace ans::scene;

// Default size mix per split: val like Gibson val (10 small : 4 large), train and test add MP3D-like homes.
SizeClass mixed_size(Split split, uint64_t scene_seed, uint32_t index) {
  if (split == Split::Val) return (index % 7 == 2 || index % 7 == 5) ? SizeClass::Large : SizeClass::Small;
  Rng rng = make_rng(scene_seed, 0x5153u);
  const double u = uniform01(rng);
  if (split == Split::Train) return u < 0.4 ? SizeClass::Small : u < 0.85 ? SizeClass::Large : SizeClass::XL;
  return u < 0.3 ? SizeClass::Small : u < 0.7 ? SizeClass::Large : SizeClass::XL;
}

struct GenerateArgs {
  std::string split, out, size = "mixed";
  int count = 0;
  uint64_t seed = 1;
  double detail = 1.0;
  size_t triangles = 50000;
  double furniture = 1.0;
  bool no_textures = false;
  int episodes = 50;  // PointNav episodes per scene (server/nav), 0 = none
};

void run_generate(const GenerateArgs& a) {
  const Split split = parse_split(a.split);
  require(a.count >= 1 && a.count <= 100000, "--count must be in [1, 100000]");
  const bool mixed = a.size == "mixed";
  if (!mixed) parse_size_class(a.size);  // validates
  GeneratorConfig base;
  base.detail = a.detail;
  base.target_triangles = a.triangles;
  base.furniture_density = a.furniture;
  base.textures = !a.no_textures;
  base.validate();

  const fs::path dir = fs::path(a.out) / to_string(split);
  std::error_code ec;
  fs::create_directories(dir, ec);
  require(!ec, "cannot create " + dir.string() + ": " + ec.message());
  Manifest manifest;
  manifest.split = to_string(split);
  manifest.seed = a.seed;
  manifest.generator = to_json(base);
  manifest.generator["size_class"] = a.size;
  std::map<std::string, int> per_class;
  nav::EpisodeGenConfig episode_cfg;
  episode_cfg.episodes = a.episodes;
  episode_cfg.validate();
  EpisodeDataset episodes;
  for (int i = 0; i < a.count; ++i) {
    const auto index = static_cast<uint32_t>(i);
    const uint64_t scene_seed = split_scene_seed(split, a.seed, index);
    GeneratorConfig cfg = base;
    cfg.size = mixed ? mixed_size(split, scene_seed, index) : parse_size_class(a.size);
    char id[96];
    std::snprintf(id, sizeof(id), "gen_%s_s%llu_%04d", to_string(split), static_cast<unsigned long long>(a.seed), i);
    const GeneratedScene s = generate_scene(cfg, scene_seed, id);
    const std::string file = std::string(id) + ".glb";
    export_glb(s.mesh, dir / file);
    manifest.scenes.push_back(manifest_entry(s, file));
    // Ground truth (server/nav): explorable area and PointNav episodes on the largest navigable region.
    const nav::SceneMaps maps = nav::build_scene_maps(s.mesh);
    manifest.scenes.back()["explorable_area_m2"] = nav::largest_component_area_m2(maps);
    Rng episode_rng = make_rng(scene_seed, 0x45504953u);
    for (auto& ep : nav::generate_pointnav_episodes(maps, file, episode_cfg, episode_rng)) {
      ep.episode_id = std::to_string(episodes.episodes.size());
      episodes.episodes.push_back(std::move(ep));
    }
    ++per_class[to_string(cfg.size)];
    std::printf("%s  %-5s %-6s free %6.1f m2  floor %6.1f m2  rooms %2zu  doors %2zu  triangles %7zu  -> %s\n", id,
                to_string(cfg.size), s.office ? "office" : "home", s.free_area_m2, s.floor_area_m2,
                s.layout.rooms.size(), s.layout.doors.size(), s.mesh.triangle_count(), (dir / file).c_str());
    std::fflush(stdout);
  }
  write_manifest(dir / "manifest.json", manifest);
  if (a.episodes > 0) write_episodes(dir / "episodes.json.gz", episodes);
  std::printf("wrote %d scenes (", a.count);
  bool first = true;
  for (const auto& [k, v] : per_class) std::printf("%s%d %s", first ? "" : ", ", v, k.c_str()), first = false;
  std::printf(") and %s\n", (dir / "manifest.json").c_str());
}

void run_info(const std::string& file, const std::string& up, double scale) {
  LoadOptions opt;
  opt.up_axis = parse_up_axis(up);
  opt.unit_scale = scale;
  const Mesh m = load_mesh(file, opt);
  const Eigen::Vector3f lo = m.bounds_min(), hi = m.bounds_max();
  std::printf("file        %s\n", file.c_str());
  std::printf("triangles   %zu\nvertices    %zu\n", m.triangle_count(), m.positions.size());
  std::printf("bounds      [%.3f, %.3f, %.3f] .. [%.3f, %.3f, %.3f] m (world, z up)\n", lo.x(), lo.y(), lo.z(), hi.x(),
              hi.y(), hi.z());
  std::printf("size        %.2f x %.2f x %.2f m\n", hi.x() - lo.x(), hi.y() - lo.y(), hi.z() - lo.z());
  std::printf("attributes  vertex colours: %s, uvs: %s\n", m.colors.empty() ? "no" : "yes",
              m.uvs.empty() ? "no" : "yes");
  std::vector<size_t> tris(m.materials.size(), 0);
  for (uint32_t t : m.triangle_material) ++tris[t];
  std::printf("materials   %zu\n", m.materials.size());
  for (size_t i = 0; i < m.materials.size(); ++i) {
    const Material& mat = m.materials[i];
    std::printf("  %-24s base (%.2f, %.2f, %.2f)  texture %-3s  triangles %zu\n", mat.name.c_str(), mat.base_color.x(),
                mat.base_color.y(), mat.base_color.z(), mat.texture >= 0 ? std::to_string(mat.texture).c_str() : "-",
                tris[i]);
  }
  std::printf("textures    %zu\n", m.textures.size());
  for (size_t i = 0; i < m.textures.size(); ++i)
    std::printf("  %zu: %s %dx%d\n", i, m.textures[i].name.c_str(), m.textures[i].width, m.textures[i].height);
  const auto floors = nav::floor_candidates(m);
  std::printf("floor heights (z m (walkable m2), largest first):");
  for (size_t i = 0; i < floors.size() && i < 8; ++i) std::printf(" %.3f (%.1f)", floors[i].z, floors[i].area_m2);
  std::printf("%s\n", floors.empty() ? " none" : "");
}

}  // namespace

void add_scenes_command(CLI::App& app) {
  auto* scenes = app.add_subcommand("scenes", "Generate procedural scene datasets and inspect mesh files");
  scenes->require_subcommand(1);

  auto args = std::make_shared<GenerateArgs>();
  auto* gen = scenes->add_subcommand("generate", "Write DIR/<split>/<scene_id>.glb and DIR/<split>/manifest.json");
  gen->add_option("--split", args->split, "train|val|test")->required()->check(CLI::IsMember({"train", "val", "test"}));
  gen->add_option("--count", args->count, "number of scenes")->required();
  gen->add_option("--seed", args->seed, "dataset seed (splits never share scene seeds)")->capture_default_str();
  gen->add_option("--out", args->out, "output folder")->required();
  gen->add_option("--size", args->size, "small|large|xl|mixed (mixed: val like Gibson val, mostly small)")
      ->capture_default_str()
      ->check(CLI::IsMember({"small", "large", "xl", "mixed"}));
  gen->add_option("--detail", args->detail, "multiplies the triangle budget (10 -> ~500k triangles)")
      ->capture_default_str();
  gen->add_option("--triangles", args->triangles, "triangle budget per scene at detail 1")->capture_default_str();
  gen->add_option("--furniture", args->furniture, "furniture density, 0 = empty rooms")->capture_default_str();
  gen->add_flag("--no-textures", args->no_textures, "base colours only");
  gen->add_option("--episodes", args->episodes, "PointNav episodes per scene into DIR/<split>/episodes.json.gz")
      ->capture_default_str();
  gen->callback([args] { run_generate(*args); });

  auto file = std::make_shared<std::string>();
  auto up = std::make_shared<std::string>("y");
  auto scale = std::make_shared<double>(1.0);
  auto* info =
      scenes->add_subcommand("info", "Print triangles, bounds, materials, textures and floor heights of a mesh");
  info->add_option("file", *file, "mesh file (.glb, .gltf, .obj, .ply, ...)")->required();
  info->add_option("--up", *up, "the file's up axis: y (glTF, habitat) or z")->capture_default_str();
  info->add_option("--scale", *scale, "file units to metres")->capture_default_str();
  info->callback([file, up, scale] { run_info(*file, *up, *scale); });
  add_scenes_episodes_command(*scenes);
}

}  // namespace ans::cli
