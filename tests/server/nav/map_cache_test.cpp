#include "server/nav/map_cache.h"

#include <gtest/gtest.h>

#include <stdlib.h>
#include <unistd.h>

#include <filesystem>

#include "common/error.h"
#include "common/files.h"
#include "tests/server/nav/test_scenes.h"

namespace ans::nav {
namespace {
namespace fs = std::filesystem;

fs::path temp_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("ans_nav_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

TEST(SceneMapsCache, RoundTripsAndRejectsOtherKeys) {
  const scene::Mesh mesh = test::box_room(3.0f, 2.0f);
  const fs::path dir = temp_dir("cache");
  const uint64_t key = scene_maps_key(mesh_hash(mesh), {}, 0.0);
  const fs::path file = scene_maps_cache_path(dir / "room.glb", key);
  EXPECT_FALSE(fs::exists(file));
  const SceneMaps built = load_or_build_scene_maps(mesh, {}, {}, file);
  ASSERT_TRUE(fs::exists(file));
  const auto read = read_scene_maps(file, key);
  ASSERT_TRUE(read.has_value());
  EXPECT_EQ(read->navigable.data, built.navigable.data);
  EXPECT_EQ(read->obstacle.data, built.obstacle.data);
  EXPECT_EQ(read->floor.data, built.floor.data);
  EXPECT_EQ(read->component_cells, built.component_cells);
  EXPECT_EQ(read->spec.origin, built.spec.origin);
  EXPECT_FALSE(read_scene_maps(file, key + 1).has_value());

  NavOptions wider;
  wider.robot_radius_m = 0.2;
  EXPECT_NE(scene_maps_key(mesh_hash(mesh), wider, 0.0), key);
  scene::Mesh moved = mesh;
  moved.positions[0].x() += 0.01f;
  EXPECT_NE(mesh_hash(moved), mesh_hash(mesh));
  fs::remove_all(dir);
}

TEST(SceneMapsCache, CorruptFileIsAnErrorAndGetsRebuilt) {
  const scene::Mesh mesh = test::box_room(3.0f, 2.0f);
  const fs::path dir = temp_dir("corrupt");
  const uint64_t key = scene_maps_key(mesh_hash(mesh), {}, 0.0);
  const fs::path file = dir / "maps.bin.gz";
  write_text_file(file, gzip("not a cache file at all"));
  EXPECT_THROW(read_scene_maps(file, key), Error);
  write_scene_maps(file, build_scene_maps(mesh), key);
  const std::string whole = gunzip(read_text_file(file), "test");
  write_text_file(file, gzip(whole.substr(0, whole.size() / 2)));  // right key, truncated grids
  EXPECT_THROW(read_scene_maps(file, key), Error);
  const SceneMaps m = load_or_build_scene_maps(mesh, {}, {}, file);
  EXPECT_NEAR(m.explorable({1.5, 1.0}).area_m2, 2.8 * 1.8, 0.0025);
  EXPECT_TRUE(read_scene_maps(file, key).has_value());
  fs::remove_all(dir);
}

// A scene folder the user cannot write to (a shared dataset): the cache goes to $ANS_CACHE_DIR and is read from
// there next time. The unwritable spot is simulated by a folder where the cache file would go (this runs as root).
TEST(SceneMapsCache, AnUnwritableSceneFolderCachesInTheUserCacheFolder) {
  const scene::Mesh mesh = test::box_room(3.0f, 2.0f);
  const fs::path dir = temp_dir("unwritable");
  const fs::path cache_root = dir / "user-cache";
  ASSERT_EQ(::setenv("ANS_CACHE_DIR", cache_root.c_str(), 1), 0);
  const uint64_t key = scene_maps_key(mesh_hash(mesh), {}, 0.0);
  const fs::path file = scene_maps_cache_path(dir / "room.glb", key);
  fs::create_directories(file);  // cannot be written as a file
  const SceneMaps built = load_or_build_scene_maps(mesh, {}, {}, file);
  const fs::path fallback = fallback_cache_path(file);
  EXPECT_EQ(fallback.parent_path(), cache_root / "navmaps");
  ASSERT_TRUE(fs::is_regular_file(fallback));
  const auto read = read_scene_maps(fallback, key);
  ASSERT_TRUE(read.has_value());
  EXPECT_EQ(read->navigable.data, built.navigable.data);
  // The next load reads it (a fallback holding another key's maps would be rebuilt instead).
  const SceneMaps again = load_or_build_scene_maps(mesh, {}, {}, file);
  EXPECT_EQ(again.navigable.data, built.navigable.data);
  EXPECT_NE(fallback_cache_path(dir / "other.glb.navmaps-1.bin.gz"), fallback);
  ::unsetenv("ANS_CACHE_DIR");
  fs::remove_all(dir);
}

}  // namespace
}  // namespace ans::nav
