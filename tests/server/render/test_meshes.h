#pragma once
// Tiny inline scenes for the renderer tests: an axis-aligned box room, a checkerboard texture, colour helpers.
#include <Eigen/Core>
#include <string>

#include "server/scene/mesh.h"

namespace ans::render::testing {

// Adds the quad a-b-c-d (two triangles) with one material and optional per-corner colours / UVs.
inline void add_quad(scene::Mesh& m, const Eigen::Vector3f& a, const Eigen::Vector3f& b, const Eigen::Vector3f& c,
                     const Eigen::Vector3f& d, uint32_t material) {
  const auto base = static_cast<uint32_t>(m.positions.size());
  for (const auto* p : {&a, &b, &c, &d}) m.positions.push_back(*p);
  // Keep per-vertex arrays complete when the mesh already has them.
  if (!m.colors.empty()) m.colors.resize(m.positions.size(), Eigen::Vector3f::Ones());
  if (!m.uvs.empty()) m.uvs.resize(m.positions.size(), Eigen::Vector2f::Zero());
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

}  // namespace ans::render::testing
