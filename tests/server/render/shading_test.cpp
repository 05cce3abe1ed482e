// Shading: textures (bilinear, UV orientation, wrap repeat), vertex colours (barycentric) and material ids, each
// against values computed by hand from the geometry.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>

#include <Eigen/LU>

#include "server/render/renderer.h"
#include "tests/server/render/test_meshes.h"

namespace ans::render {
namespace {

constexpr int kSize = 64;

// A 4 x 4 m quad in the plane x = 2, facing a camera at the origin that looks along +x (hfov 90): the quad fills
// the image exactly. Corners a (left-bottom), b (right-bottom), c (right-top), d (left-top); left is +y.
scene::Mesh wall_quad(const Eigen::Vector2f* uv, const Eigen::Vector3f* color, int texture) {
  scene::Mesh m;
  m.source = "test:wall_quad";
  m.materials.push_back({"wall", {1.0f, 1.0f, 1.0f}, texture});
  if (texture >= 0) m.textures.push_back(testing::checkerboard(kSize, 4));
  testing::add_quad(m, {2, 2, -2}, {2, -2, -2}, {2, -2, 2}, {2, 2, 2}, 0, uv, color);
  return m;
}

FrameBatch render_wall(const RenderScene& scene, bool material_ids = false) {
  CameraConfig cam;
  cam.width = cam.height = kSize;
  cam.material_ids = material_ids;
  Renderer renderer(cam, 2);
  const View view(&scene, CameraPose3{});  // identity: forward +x, left +y, up +z
  FrameBatch out;
  renderer.render(std::span(&view, 1), out);
  return out;
}

// Pixel centre offsets in the tangent plane (a to the right, b up) and the headlight term for that pixel.
void pixel_ray(int row, int col, double& a, double& b, double& light) {
  a = (col + 0.5) / kSize * 2.0 - 1.0;
  b = 1.0 - (row + 0.5) / kSize * 2.0;
  light = kAmbient + kHeadlight / std::sqrt(1.0 + a * a + b * b);  // |n.d| / |d| for a wall facing the camera
}

bool checker_white(int tex_row, int tex_col) { return ((tex_row / 16) + (tex_col / 16)) % 2 == 0; }

TEST(RendererShading, TextureSampledAtTexelCentresMatchesCheckerboard) {
  const Eigen::Vector2f uv[4] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};  // UV (0, 0) = bottom-left of the image
  const auto scene = RenderScene::build(wall_quad(uv, nullptr, 0));
  const FrameBatch out = render_wall(*scene);
  int bad = 0;
  for (int r = 0; r < kSize; ++r)
    for (int c = 0; c < kSize; ++c) {
      double a, b, light;
      pixel_ray(r, c, a, b, light);
      // Image pixel (r, c) lands on texel centre (r, c): texture row 0 (the top) is at the top of the image.
      const double expect = checker_white(r, c) ? 255.0 * light : 0.0;
      for (int k = 0; k < 3; ++k)
        if (std::abs(out.rgb(0)[(r * kSize + c) * 3 + k] - expect) > 1.0) ++bad;
    }
  EXPECT_EQ(bad, 0);
}

// Left half textured, right half an untextured material of the same textured scene. The halves split at a tile
// boundary, so the right half's packets have no textured lane and take the shader's no-texture path.
TEST(RendererShading, UntexturedPacketsInTexturedSceneKeepBaseColour) {
  scene::Mesh m;
  m.source = "test:half_textured_wall";
  m.materials.push_back({"wall_textured", {1.0f, 1.0f, 1.0f}, 0});
  m.materials.push_back({"wall_paint", {0.5f, 0.25f, 1.0f}, -1});
  m.textures.push_back(testing::checkerboard(kSize, 4));
  const Eigen::Vector2f uv[4] = {{0, 0}, {0.5f, 0}, {0.5f, 1}, {0, 1}};
  testing::add_quad(m, {2, 2, -2}, {2, 0, -2}, {2, 0, 2}, {2, 2, 2}, 0, uv);
  testing::add_quad(m, {2, 0, -2}, {2, -2, -2}, {2, -2, 2}, {2, 0, 2}, 1, uv);
  const auto scene = RenderScene::build(m);
  const FrameBatch out = render_wall(*scene);
  const double base[3] = {0.5, 0.25, 1.0};
  int bad = 0;
  for (int r = 0; r < kSize; ++r)
    for (int c = 0; c < kSize; ++c) {
      double a, b, light;
      pixel_ray(r, c, a, b, light);
      for (int k = 0; k < 3; ++k) {
        const double expect = c < kSize / 2 ? (checker_white(r, c) ? 255.0 * light : 0.0) : base[k] * 255.0 * light;
        if (std::abs(out.rgb(0)[(r * kSize + c) * 3 + k] - expect) > 1.0) ++bad;
      }
    }
  EXPECT_EQ(bad, 0);
}

TEST(RendererShading, TextureWrapsAndRepeats) {
  const Eigen::Vector2f uv[4] = {{0, 0}, {2, 0}, {2, 2}, {0, 2}};  // two periods each way
  const auto scene = RenderScene::build(wall_quad(uv, nullptr, 0));
  const FrameBatch out = render_wall(*scene);
  int checked = 0, bad = 0;
  for (int r = 0; r < kSize; ++r)
    for (int c = 0; c < kSize; ++c) {
      // The sample falls halfway between texels 2c and 2c + 1 (mod 64); skip pairs that straddle a cell edge.
      const int tr = (2 * r) % kSize, tc = (2 * c) % kSize;
      if ((tr + 1) % 16 == 0 || (tc + 1) % 16 == 0) continue;
      double a, b, light;
      pixel_ray(r, c, a, b, light);
      const double expect = checker_white(tr, tc) ? 255.0 * light : 0.0;
      ++checked;
      if (std::abs(out.rgb(0)[(r * kSize + c) * 3] - expect) > 1.0) ++bad;
    }
  EXPECT_GT(checked, kSize * kSize / 2);
  EXPECT_EQ(bad, 0);
}

TEST(RendererShading, VertexColoursInterpolateBarycentrically) {
  const Eigen::Vector3f color[4] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {1, 1, 1}};
  const auto scene = RenderScene::build(wall_quad(nullptr, color, -1));
  const FrameBatch out = render_wall(*scene);
  // Corners in the wall's (y, z) plane; triangles a-b-c and a-c-d.
  const Eigen::Vector2d P[4] = {{2, -2}, {-2, -2}, {-2, 2}, {2, 2}};
  int bad = 0;
  for (int r = 0; r < kSize; ++r)
    for (int c = 0; c < kSize; ++c) {
      double a, b, light;
      pixel_ray(r, c, a, b, light);
      const Eigen::Vector2d p(-2.0 * a, 2.0 * b);  // hit point: origin + 2 * (1, -a, b)
      const int tri[2][3] = {{0, 1, 2}, {0, 2, 3}};
      Eigen::Vector3d expect = Eigen::Vector3d::Zero();
      for (const auto& t : tri) {
        Eigen::Matrix2d M;
        M << P[t[1]] - P[t[0]], P[t[2]] - P[t[0]];
        const Eigen::Vector2d uv = M.inverse() * (p - P[t[0]]);
        if (uv.minCoeff() < -1e-9 || uv.sum() > 1.0 + 1e-9) continue;
        const double w[3] = {1.0 - uv.sum(), uv.x(), uv.y()};
        expect.setZero();
        for (int k = 0; k < 3; ++k) expect += w[k] * color[t[k]].cast<double>();
        break;
      }
      for (int k = 0; k < 3; ++k)
        if (std::abs(out.rgb(0)[(r * kSize + c) * 3 + k] - 255.0 * expect[k] * light) > 1.0) ++bad;
    }
  EXPECT_EQ(bad, 0);
}

TEST(RendererShading, MaterialIdsAreMaterialIndexPlusOne) {
  const auto scene = RenderScene::build(testing::box_room(-2, 3, -1.5f, 2.5f, 2.6f));
  CameraConfig cam;
  cam.width = cam.height = 33;
  cam.material_ids = true;
  Renderer renderer(cam, 1);
  const View view(scene.get(), Pose2{0.0, 0.0, 0.0}, 0.0);  // facing the east wall (material 3)
  FrameBatch out;
  renderer.render(std::span(&view, 1), out);
  ASSERT_TRUE(out.has_material_ids());
  EXPECT_EQ(out.material_id(0)[16 * 33 + 16], 4);   // east wall
  EXPECT_EQ(out.material_id(0)[32 * 33 + 16], 1);   // bottom row: floor
  EXPECT_EQ(out.material_id(0)[0], 2);              // top-left corner: ceiling
}

TEST(RendererShading, WallsAndFloorAreDistinguishable) {
  // Same albedo everywhere: only the headlight term tells surfaces apart.
  scene::Mesh m = testing::box_room(-2, 3, -1.5f, 2.5f, 2.6f);
  for (auto& mat : m.materials) mat.base_color = {0.8f, 0.8f, 0.8f};
  const auto scene = RenderScene::build(m);
  CameraConfig cam;
  cam.width = cam.height = 33;
  Renderer renderer(cam, 1);
  const View view(scene.get(), Pose2{0.0, 0.0, 0.0}, 0.0);
  FrameBatch out;
  renderer.render(std::span(&view, 1), out);
  const int wall = out.rgb(0)[(16 * 33 + 16) * 3], floor = out.rgb(0)[(26 * 33 + 16) * 3];  // floor seen at ~30 deg below the horizon
  EXPECT_GT(wall - floor, 40);
}

}  // namespace
}  // namespace ans::render
