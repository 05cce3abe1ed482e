#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <string>

#include "common/error.h"
#include "server/render/render_scene.h"
#include "tests/server/render/test_meshes.h"

namespace ans::render {
namespace {

void expect_rejected(const std::function<void(scene::Mesh&)>& corrupt, const std::string& problem) {
  scene::Mesh m = testing::box_room(0, 1, 0, 1, 1);
  corrupt(m);
  try {
    RenderScene::build(m);
    ADD_FAILURE() << "expected an error about " << problem;
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("test:box_room"), std::string::npos) << what;  // names the mesh
    EXPECT_NE(what.find(problem), std::string::npos) << what;
  }
}

TEST(RenderScene, BuildsAndReportsCounts) {
  const auto scene = RenderScene::build(testing::box_room(0, 4, 0, 3, 2.5f));
  EXPECT_EQ(scene->triangle_count(), 12u);
  EXPECT_EQ(scene->material_count(), 6u);
  EXPECT_EQ(scene->source(), "test:box_room");
  EXPECT_TRUE(scene->bounds_max().isApprox(Eigen::Vector3f(4, 3, 2.5f)));
}

TEST(RenderScene, RejectsBadMeshes) {
  expect_rejected([](scene::Mesh& m) { m.indices[5] = 999; }, "out of range");
  expect_rejected([](scene::Mesh& m) { m.indices.pop_back(); }, "multiple of 3");
  expect_rejected([](scene::Mesh& m) { m.positions[2].x() = std::nanf(""); }, "non-finite");
  expect_rejected([](scene::Mesh& m) { m.triangle_material[0] = 17; }, "material 17");
  expect_rejected([](scene::Mesh& m) { m.triangle_material.pop_back(); }, "triangle materials");
  expect_rejected([](scene::Mesh& m) { m.colors.resize(3); }, "vertex colours");
  expect_rejected([](scene::Mesh& m) { m.uvs.resize(2); }, "UVs");
  expect_rejected([](scene::Mesh& m) { m.materials[1].texture = 0; }, "texture 0");
  expect_rejected([](scene::Mesh& m) { m.indices.clear(); m.triangle_material.clear(); }, "no triangles");
  expect_rejected([](scene::Mesh& m) {
    m.textures.push_back(testing::checkerboard(4, 2));
    m.textures[0].rgb.resize(5);
  }, "RGB8");
}

}  // namespace
}  // namespace ans::render
