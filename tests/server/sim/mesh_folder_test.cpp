// Any folder of meshes as a scene pool (server/sim/mesh_folder.h): found recursively, ids from the relative path,
// a file that does not load skipped with one line, and the manifest `ans scenes index` writes loads the same way
// (with each file's up axis).
#include "server/sim/mesh_folder.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <fstream>

#include "common/error.h"
#include "server/scene/exporter.h"
#include "server/scene/manifest.h"
#include "tests/server/sim/test_scenes.h"

namespace ans::sim {
namespace {

namespace fs = std::filesystem;

TEST(MeshFolder, EveryMeshUnderTheFolderIsASceneAndBadOnesAreSkipped) {
  const fs::path dir = fs::temp_directory_path() / ("ans-mesh-folder-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir / "flats" / "a");
  scene::export_glb(testing::box_room(4.0f, 3.0f), dir / "flats" / "a" / "room.glb");
  scene::export_glb(testing::box_room(10.0f, 8.0f), dir / "hall.GLB");  // extension in capitals
  scene::export_glb(testing::box_room(5.0f, 2.0f), dir / "z-up.glb", scene::UpAxis::Z);
  std::ofstream(dir / "flats" / "broken.obj") << "v 0 0\nf 1 2 3\n";
  std::ofstream(dir / "notes.txt") << "not a mesh\n";

  EXPECT_EQ(find_mesh_files(dir).size(), 4u);
  const FolderIndex index = index_mesh_folder(dir);
  ASSERT_EQ(index.scenes.size(), 3u);  // hall, flats/a/room and z-up (read y-up: a wall-sized "floor", but loads)
  ASSERT_EQ(index.skipped.size(), 1u);
  EXPECT_NE(index.skipped[0].find("flats/broken.obj"), std::string::npos) << index.skipped[0];
  EXPECT_EQ(index.scenes[0].id, "flats/a/room");
  EXPECT_EQ(index.scenes[1].id, "hall");
  EXPECT_EQ(index.scenes[0].size_class, "small");
  EXPECT_EQ(index.scenes[1].size_class, "large");  // ~80 m2
  const nlohmann::json& hall = index.manifest.scenes[1];
  EXPECT_EQ(hall["file"], "hall.GLB");
  EXPECT_NEAR(hall["explorable_m2"].get<double>(), 80.0, 8.0);
  EXPECT_GT(hall["triangles"].get<std::size_t>(), 10u);
  EXPECT_EQ(hall["up_axis"], "y");

  // --scenes DIR without a manifest: the same scenes.
  const std::vector<SceneEntry> loaded = load_scene_folder(dir);
  ASSERT_EQ(loaded.size(), 3u);
  EXPECT_EQ(loaded[1].id, "hall");

  // The written manifest, with the z-up file marked as such, is what load_scene_folder reads from then on.
  scene::Manifest m = index.manifest;
  m.scenes[2]["up_axis"] = "z";
  scene::write_manifest(dir / "manifest.json", m);
  const std::vector<SceneEntry> from_manifest = load_scene_folder(dir);
  ASSERT_EQ(from_manifest.size(), 3u);
  EXPECT_EQ(from_manifest[2].id, "z-up");
  EXPECT_NEAR(from_manifest[2].model->maps().navigable_area_m2(), index.scenes[0].model->maps().navigable_area_m2() *
                                                                      10.0 / 12.0, 2.0);  // a 5 x 2 floor read z-up
  m.scenes[2]["up_axis"] = "x";
  scene::write_manifest(dir / "manifest.json", m);
  EXPECT_THROW(load_scene_folder(dir), Error);
  fs::remove_all(dir);
  EXPECT_THROW(index_mesh_folder(dir), Error);
}

}  // namespace
}  // namespace ans::sim
