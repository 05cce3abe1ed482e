#pragma once
// Any folder of mesh files that assimp reads (a user's scans or building models, no manifest.json): what
// `--scenes DIR` takes when DIR has no manifest, and what `ans scenes index DIR` writes a manifest for.
#include <filesystem>
#include <string>
#include <vector>

#include "server/scene/manifest.h"
#include "server/sim/scene_set.h"

namespace ans::sim {

// .glb .gltf .obj .ply .fbx .dae .ifc .stl .off (any case).
bool is_mesh_file(const std::filesystem::path& file);
// The mesh files under dir, recursively, sorted (so ids and order do not depend on the file system).
std::vector<std::filesystem::path> find_mesh_files(const std::filesystem::path& dir);

struct FolderIndex {
  scene::Manifest manifest;          // one entry per scene that loaded: scene_id, file, size_class and its figures
  std::vector<SceneEntry> scenes;    // loaded
  std::vector<std::string> skipped;  // one line per file that did not load (also logged)
};

// Loads every mesh file under dir (scene id: its path relative to dir without the extension, e.g. "fzk/house"),
// with the maps cached next to each file. A file that does not load is skipped with one line; none loading is an
// ans::Error naming the folder. Manifest entries also carry triangles, floor heights, navigable and explorable
// area (largest region, m2), textures, up_axis and unit_scale; size class by explorable area (< 50 m2: small,
// as the paper splits Gibson).
FolderIndex index_mesh_folder(const std::filesystem::path& dir, const SceneModelOptions& options = {});

}  // namespace ans::sim
