#pragma once
// Caching SceneMaps next to the scene file: a gzip-compressed binary keyed by a hash of the mesh geometry, the
// options and the floor height (so every start on the same floor shares one file), so a scene's maps are computed once and later loads (and every episode reset) are
// cheap. A missing, stale or corrupt cache file is rebuilt (a warning for corrupt ones), never trusted.
#include <cstdint>
#include <filesystem>
#include <optional>

#include "server/nav/top_down.h"

namespace ans::nav {

uint64_t mesh_hash(const scene::Mesh& mesh);  // FNV-1a over positions and indices
uint64_t scene_maps_key(uint64_t mesh_hash, const NavOptions& options, double floor_z);

// "<scene_file>.navmaps-<key as 16 hex digits>.bin.gz"
std::filesystem::path scene_maps_cache_path(const std::filesystem::path& scene_file, uint64_t key);

void write_scene_maps(const std::filesystem::path& path, const SceneMaps& maps, uint64_t key);
// nullopt when the file is missing or was written for another key; ans::Error naming the file when corrupt.
std::optional<SceneMaps> read_scene_maps(const std::filesystem::path& path, uint64_t key);

// Where the cache of a scene in a folder the user cannot write to goes: $ANS_CACHE_DIR, else
// $XDG_CACHE_HOME/ans, else ~/.cache/ans, under navmaps/, named by a hash of cache_file's full path.
std::filesystem::path fallback_cache_path(const std::filesystem::path& cache_file);

// Finds the floor (cheap), then reads cache_file (or its fallback_cache_path) when it matches, else builds and
// writes it; where cache_file cannot be written, to the fallback (one info line; neither: one warning). cache_file is typically scene_maps_cache_path(scene_file, key) for a per-floor file name; a fixed
// name works too (a file for another key is replaced).
SceneMaps load_or_build_scene_maps(const scene::Mesh& mesh, const NavOptions& options, const FloorQuery& floor,
                                   const std::filesystem::path& cache_file);

}  // namespace ans::nav
