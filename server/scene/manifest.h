#pragma once
// Per-split manifests of generated scenes (DIR/<split>/manifest.json). Each scene entry is a JSON object so later
// stages can add their own fields (e.g. explorable_area_m2, episodes) without touching this code:
//   {"split": "val", "seed": 1, "generator": {...}, "scenes": [{"scene_id", "file", "size_class", "kind",
//    "floor_area_m2", "free_area_m2", "triangles", "ceiling_m", "rooms": [{"id", "type", "area_m2", "polygon"}],
//    "doors": [{"center", "width_m", "rooms"}], "seed"}]}
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "server/scene/generator.h"

namespace ans::scene {

struct Manifest {
  std::string split;
  uint64_t seed = 0;
  nlohmann::json generator = nlohmann::json::object();  // the GeneratorConfig that produced it
  std::vector<nlohmann::json> scenes;                    // one object per scene, see above
};

// `file` is relative to the manifest's folder.
nlohmann::json manifest_entry(const GeneratedScene& scene, const std::string& file);
nlohmann::json to_json(const GeneratorConfig& config);

void write_manifest(const std::filesystem::path& path, const Manifest& manifest);
// Throws ans::Error naming the file and the entry when scene_id or file is missing.
Manifest read_manifest(const std::filesystem::path& path);

}  // namespace ans::scene
