#include "server/scene/exporter.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <map>

#include "common/error.h"
#include "server/scene/generator.h"
#include "server/scene/loader.h"
#include "tests/server/scene/test_files.h"

namespace ans::scene {
namespace {

TEST(ExportGlb, RoundTripsThroughLoadMesh) {
  const auto dir = testing::make_temp_dir();
  GeneratorConfig c;
  c.target_triangles = 10000;
  const auto s = generate_scene(c, 5);
  export_glb(s.mesh, dir / "scene.glb");
  const Mesh m = load_mesh(dir / "scene.glb");  // y-up, like habitat's files
  EXPECT_EQ(m.triangle_count(), s.mesh.triangle_count());
  EXPECT_TRUE(m.bounds_min().isApprox(s.mesh.bounds_min(), 1e-4f));
  EXPECT_TRUE(m.bounds_max().isApprox(s.mesh.bounds_max(), 1e-4f));
  ASSERT_EQ(m.colors.size(), m.positions.size());
  ASSERT_EQ(m.uvs.size(), m.positions.size());
  ASSERT_EQ(m.textures.size(), s.mesh.textures.size());
  // Materials survive by name, colour and texture content; compare triangle areas per material name.
  std::map<std::string, double> area_in, area_out;
  auto areas = [](const Mesh& mesh, std::map<std::string, double>& out) {
    for (size_t t = 0; t < mesh.triangle_count(); ++t) {
      const auto& a = mesh.positions[mesh.indices[3 * t]];
      const auto& b = mesh.positions[mesh.indices[3 * t + 1]];
      const auto& cc = mesh.positions[mesh.indices[3 * t + 2]];
      out[mesh.materials[mesh.triangle_material[t]].name] += 0.5 * (b - a).cross(cc - a).norm();
    }
  };
  areas(s.mesh, area_in);
  areas(m, area_out);
  ASSERT_EQ(area_in.size(), area_out.size());
  for (const auto& [name, a] : area_in) EXPECT_NEAR(area_out[name], a, 1e-3 * a + 1e-6) << name;
  for (const Material& mat : m.materials) {
    if (mat.texture < 0) continue;
    const Texture& t = m.textures[mat.texture];
    bool same = false;
    for (const Texture& orig : s.mesh.textures) same |= orig.rgb == t.rgb;  // PNG is lossless
    EXPECT_TRUE(same) << mat.name;
  }
  // Base colour of an untextured material.
  for (const Material& orig : s.mesh.materials) {
    if (orig.texture >= 0) continue;
    bool found = false;
    for (const Material& mat : m.materials)
      found |= mat.name == orig.name && mat.base_color.isApprox(orig.base_color, 1e-4f);
    EXPECT_TRUE(found) << orig.name;
  }
  // Vertex colours and UVs of a vertex: find the loaded vertex nearest to the first generated one.
  const Eigen::Vector3f p0 = s.mesh.positions[0];
  size_t best = 0;
  for (size_t i = 0; i < m.positions.size(); ++i)
    if ((m.positions[i] - p0).squaredNorm() < (m.positions[best] - p0).squaredNorm()) best = i;
  EXPECT_LT((m.positions[best] - p0).norm(), 1e-4f);
  EXPECT_NEAR(m.colors[best].x(), s.mesh.colors[0].x(), 1e-3f);
  EXPECT_NEAR(m.bounds_min().z(), s.mesh.bounds_min().z(), 1e-4f);  // the floor stays at z = 0
}

TEST(ExportGlb, ZUpFileLoadsWithZUp) {
  const auto dir = testing::make_temp_dir();
  Mesh mesh;
  mesh.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0.5f}};
  mesh.indices = {0, 1, 2};
  mesh.triangle_material = {0};
  mesh.materials.push_back({"floor_tile", {0.1f, 0.2f, 0.3f}, -1});
  export_glb(mesh, dir / "z.glb", UpAxis::Z);
  const Mesh m = load_mesh(dir / "z.glb", {.up_axis = UpAxis::Z});
  EXPECT_TRUE(m.bounds_max().isApprox(Eigen::Vector3f(1, 1, 0.5f)));
  EXPECT_EQ(m.materials.at(m.triangle_material[0]).name, "floor_tile");
}

TEST(ExportGlb, EmptyMeshIsAnError) {
  const auto dir = testing::make_temp_dir();
  EXPECT_THROW(export_glb(Mesh{}, dir / "e.glb"), Error);
}

}  // namespace
}  // namespace ans::scene
