#include "server/scene/manifest.h"

#include <gtest/gtest.h>

#include "common/error.h"
#include "common/files.h"
#include "tests/server/scene/test_files.h"

namespace ans::scene {
namespace {

TEST(Manifest, EntryDescribesSceneAndRoundTrips) {
  const auto dir = testing::make_temp_dir();
  GeneratorConfig c;
  c.size = SizeClass::Large;
  c.target_triangles = 5000;
  const GeneratedScene s = generate_scene(c, 9, "gen_val_s1_0000");
  Manifest m;
  m.split = "val";
  m.seed = 1;
  m.generator = to_json(c);
  m.scenes.push_back(manifest_entry(s, "gen_val_s1_0000.glb"));
  m.scenes.back()["explorable_area_m2"] = 42.0;  // later stages add fields
  write_manifest(dir / "manifest.json", m);
  const Manifest back = read_manifest(dir / "manifest.json");
  ASSERT_EQ(back.scenes.size(), 1u);
  const auto& e = back.scenes[0];
  EXPECT_EQ(e["scene_id"], "gen_val_s1_0000");
  EXPECT_EQ(e["file"], "gen_val_s1_0000.glb");
  EXPECT_EQ(e["size_class"], "large");
  EXPECT_EQ(e["triangles"].get<size_t>(), s.mesh.triangle_count());
  EXPECT_EQ(e["rooms"].size(), s.layout.rooms.size());
  EXPECT_NEAR(e["free_area_m2"].get<double>(), s.free_area_m2, 1e-3);
  EXPECT_EQ(e["explorable_area_m2"], 42.0);
  EXPECT_EQ(back.split, "val");
  EXPECT_EQ(back.generator["size_class"], "large");
  double rooms_area = 0;
  for (const auto& r : e["rooms"]) {
    EXPECT_GE(r["polygon"].size(), 4u);
    rooms_area += r["area_m2"].get<double>();
  }
  EXPECT_GE(rooms_area, s.floor_area_m2);  // polygons run on wall centre lines
}

TEST(Manifest, MissingFieldsAreErrors) {
  const auto dir = testing::make_temp_dir();
  write_json_file(dir / "m.json", nlohmann::json{{"scenes", {{{"scene_id", "a"}}}}});
  EXPECT_THROW(read_manifest(dir / "m.json"), Error);
  write_json_file(dir / "n.json", nlohmann::json{{"split", "val"}});
  EXPECT_THROW(read_manifest(dir / "n.json"), Error);
}

}  // namespace
}  // namespace ans::scene
