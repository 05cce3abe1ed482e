#include "server/sim/mesh_folder.h"

#include <algorithm>
#include <cctype>

#include "common/error.h"
#include "common/log.h"
#include "server/nav/episode_generation.h"
#include "server/nav/floor.h"
#include "server/scene/loader.h"

namespace ans::sim {

namespace fs = std::filesystem;

bool is_mesh_file(const fs::path& file) {
  static const char* const kExtensions[] = {".glb", ".gltf", ".obj", ".ply", ".fbx", ".dae", ".ifc", ".stl", ".off"};
  std::string ext = file.extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return std::any_of(std::begin(kExtensions), std::end(kExtensions), [&](const char* e) { return ext == e; });
}

std::vector<fs::path> find_mesh_files(const fs::path& dir) {
  require(fs::is_directory(dir), "scenes: " + dir.string() + " is not a folder");
  std::vector<fs::path> found;
  for (const auto& e : fs::recursive_directory_iterator(dir, fs::directory_options::skip_permission_denied))
    if (e.is_regular_file() && is_mesh_file(e.path())) found.push_back(e.path());
  std::sort(found.begin(), found.end());
  return found;
}

FolderIndex index_mesh_folder(const fs::path& dir, const SceneModelOptions& options) {
  FolderIndex out;
  out.manifest.split = "custom";
  const std::vector<fs::path> files = find_mesh_files(dir);
  require(!files.empty(), "scenes: " + dir.string() + " has no manifest.json and no mesh file (" +
                              "glb, gltf, obj, ply, fbx, dae, ifc, stl, off) under it");
  for (const fs::path& file : files) {
    const fs::path rel = file.lexically_relative(dir);
    const std::string id = (rel.parent_path() / rel.stem()).generic_string();
    SceneEntry s;
    s.id = id;
    s.file = file;
    try {
      s.model = SceneModel::load(file, options);
    } catch (const Error& e) {
      out.skipped.push_back("scene " + rel.generic_string() + " skipped: " + e.what());
      log::warn("scenes", out.skipped.back());
      continue;
    }
    const nav::SceneMaps& maps = s.model->maps();
    const double explorable = nav::largest_component_area_m2(maps);
    s.size_class = explorable < 50.0 ? "small" : "large";
    nlohmann::json floors = nlohmann::json::array();
    for (const nav::FloorCandidate& f : nav::floor_candidates(s.model->mesh(), options.nav.floor))
      if (floors.size() < 8) floors.push_back({{"z_m", f.z}, {"walkable_m2", f.area_m2}});
    out.manifest.scenes.push_back({{"scene_id", id},
                                   {"file", rel.generic_string()},
                                   {"size_class", s.size_class},
                                   {"triangles", s.model->mesh().triangle_count()},
                                   {"textures", s.model->mesh().textures.size()},
                                   {"floor_z_m", s.model->floor_z()},
                                   {"floors", floors},
                                   {"navigable_m2", maps.navigable_area_m2()},
                                   {"explorable_m2", explorable},
                                   {"up_axis", scene::to_string(options.load.up_axis)},
                                   {"unit_scale", options.load.unit_scale}});
    log::info("scenes", id, " (", s.size_class, "): ", s.model->mesh().triangle_count(), " triangles, explorable ",
              explorable, " m2");
    out.scenes.push_back(std::move(s));
  }
  require(!out.scenes.empty(), "scenes: no mesh file under " + dir.string() + " could be loaded (" +
                                   std::to_string(out.skipped.size()) + " skipped)");
  return out;
}

}  // namespace ans::sim
