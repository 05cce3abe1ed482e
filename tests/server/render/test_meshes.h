#pragma once
// Tiny inline scenes for the renderer tests: an axis-aligned box room, a checkerboard texture, colour helpers.
#include <Eigen/Core>
#include <string>

#include "server/scene/mesh.h"

namespace ans::render::testing {

// Adds the quad a-b-c-d (triangles a-b-c and a-c-d) with one material. uv / color (4 entries, one per corner, or
// null) switch the mesh's per-vertex UVs / colours on; vertices without them get (0, 0) / white.
inline void add_quad(scene::Mesh& m, const Eigen::Vector3f& a, const Eigen::Vector3f& b, const Eigen::Vector3f& c,
                     const Eigen::Vector3f& d, uint32_t material, const Eigen::Vector2f* uv = nullptr,
                     const Eigen::Vector3f* color = nullptr) {
  const auto base = static_cast<uint32_t>(m.positions.size());
  for (const auto* p : {&a, &b, &c, &d}) m.positions.push_back(*p);
  if (uv || !m.uvs.empty()) {
    m.uvs.resize(base, Eigen::Vector2f::Zero());
    for (int k = 0; k < 4; ++k) m.uvs.push_back(uv ? uv[k] : Eigen::Vector2f::Zero());
  }
  if (color || !m.colors.empty()) {
    m.colors.resize(base, Eigen::Vector3f::Ones());
    for (int k = 0; k < 4; ++k) m.colors.push_back(color ? color[k] : Eigen::Vector3f::Ones());
  }
  for (uint32_t i : {0u, 1u, 2u, 0u, 2u, 3u}) m.indices.push_back(base + i);
  m.triangle_material.push_back(material);
  m.triangle_material.push_back(material);
}

// A closed box room [x0, x1] x [y0, y1] x [0, h], one material per face: 0 floor, 1 ceiling, 2 west (x0),
// 3 east (x1), 4 south (y0), 5 north (y1), each with its own base colour.
inline scene::Mesh box_room(float x0, float x1, float y0, float y1, float h) {
  scene::Mesh m;
  m.source = "test:box_room";
  const char* names[] = {"floor", "ceiling", "wall_west", "wall_east", "wall_south", "wall_north"};
  const Eigen::Vector3f colors[] = {{0.6f, 0.5f, 0.4f}, {0.9f, 0.9f, 0.9f}, {0.8f, 0.2f, 0.2f},
                                    {0.2f, 0.8f, 0.2f}, {0.2f, 0.2f, 0.8f}, {0.8f, 0.8f, 0.2f}};
  for (int i = 0; i < 6; ++i) m.materials.push_back({names[i], colors[i], -1});
  using V = Eigen::Vector3f;
  add_quad(m, V(x0, y0, 0), V(x1, y0, 0), V(x1, y1, 0), V(x0, y1, 0), 0);
  add_quad(m, V(x0, y0, h), V(x0, y1, h), V(x1, y1, h), V(x1, y0, h), 1);
  add_quad(m, V(x0, y0, 0), V(x0, y1, 0), V(x0, y1, h), V(x0, y0, h), 2);
  add_quad(m, V(x1, y0, 0), V(x1, y0, h), V(x1, y1, h), V(x1, y1, 0), 3);
  add_quad(m, V(x0, y0, 0), V(x0, y0, h), V(x1, y0, h), V(x1, y0, 0), 4);
  add_quad(m, V(x0, y1, 0), V(x1, y1, 0), V(x1, y1, h), V(x0, y1, h), 5);
  return m;
}

// An n x n checkerboard of `cells` x `cells` squares, black and white, RGB8 top row first.
inline scene::Texture checkerboard(int n, int cells) {
  scene::Texture t;
  t.name = "checker";
  t.width = t.height = n;
  t.rgb.resize(static_cast<size_t>(n) * n * 3);
  for (int r = 0; r < n; ++r)
    for (int c = 0; c < n; ++c) {
      const bool white = ((r * cells / n) + (c * cells / n)) % 2 == 0;
      for (int k = 0; k < 3; ++k) t.rgb[(static_cast<size_t>(r) * n + c) * 3 + k] = white ? 255 : 0;
    }
  return t;
}

// The golden-image scene: a 4 x 3 x 2.5 m room with a checkerboard-textured floor (UVs repeat 4 x 3 times), a
// vertex-coloured west wall, flat-coloured other walls and a 1 x 0.6 x 0.8 m box standing in the room.
inline scene::Mesh golden_scene() {
  scene::Mesh m = box_room(0.0f, 4.0f, 0.0f, 3.0f, 2.5f);
  m.source = "test:golden_scene";
  m.textures.push_back(checkerboard(32, 2));
  m.materials[0].texture = 0;
  m.materials[0].base_color = {1.0f, 0.9f, 0.8f};
  // box_room's quads are, in order: floor (vertices 0-3), ceiling, west wall (8-11), ...
  m.uvs.assign(m.positions.size(), Eigen::Vector2f::Zero());
  m.colors.assign(m.positions.size(), Eigen::Vector3f::Ones());
  for (int k = 0; k < 4; ++k) {
    const Eigen::Vector3f& p = m.positions[k];
    m.uvs[k] = Eigen::Vector2f(p.x(), p.y());  // one checker period per metre
  }
  const Eigen::Vector3f west[4] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {1, 1, 1}};
  for (int k = 0; k < 4; ++k) m.colors[8 + k] = west[k];
  m.materials[2].base_color = {1.0f, 1.0f, 1.0f};
  m.materials.push_back({"furniture_box", {0.3f, 0.6f, 0.9f}, -1});
  const auto mat = static_cast<uint32_t>(m.materials.size() - 1);
  using V = Eigen::Vector3f;
  const V lo(2.0f, 1.2f, 0.0f), hi(3.0f, 1.8f, 0.8f);
  add_quad(m, V(lo.x(), lo.y(), hi.z()), V(hi.x(), lo.y(), hi.z()), V(hi.x(), hi.y(), hi.z()), V(lo.x(), hi.y(), hi.z()), mat);
  add_quad(m, V(lo.x(), lo.y(), lo.z()), V(lo.x(), hi.y(), lo.z()), V(lo.x(), hi.y(), hi.z()), V(lo.x(), lo.y(), hi.z()), mat);
  add_quad(m, V(hi.x(), lo.y(), lo.z()), V(hi.x(), lo.y(), hi.z()), V(hi.x(), hi.y(), hi.z()), V(hi.x(), hi.y(), lo.z()), mat);
  add_quad(m, V(lo.x(), lo.y(), lo.z()), V(lo.x(), lo.y(), hi.z()), V(hi.x(), lo.y(), hi.z()), V(hi.x(), lo.y(), lo.z()), mat);
  add_quad(m, V(lo.x(), hi.y(), lo.z()), V(hi.x(), hi.y(), lo.z()), V(hi.x(), hi.y(), hi.z()), V(lo.x(), hi.y(), hi.z()), mat);
  return m;
}

}  // namespace ans::render::testing
