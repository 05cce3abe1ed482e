#pragma once
// Tiny hand-built scenes for simulator tests: a floor and axis-aligned boxes.
#include <array>
#include <string>

#include "server/scene/mesh.h"

namespace ans::sim::testing {

inline int add_material(scene::Mesh& m, const std::string& name, Eigen::Vector3f color) {
  for (size_t i = 0; i < m.materials.size(); ++i)
    if (m.materials[i].name == name) return static_cast<int>(i);
  m.materials.push_back({name, color, -1});
  return static_cast<int>(m.materials.size()) - 1;
}

// Two triangles, counter-clockwise seen from +z when u x v points up.
inline void add_quad(scene::Mesh& m, Eigen::Vector3f o, Eigen::Vector3f u, Eigen::Vector3f v, int material) {
  const uint32_t base = static_cast<uint32_t>(m.positions.size());
  m.positions.insert(m.positions.end(), {o, o + u, o + u + v, o + v});
  m.indices.insert(m.indices.end(), {base, base + 1, base + 2, base, base + 2, base + 3});
  m.triangle_material.insert(m.triangle_material.end(), {uint32_t(material), uint32_t(material)});
}

inline void add_box(scene::Mesh& m, Eigen::Vector3f lo, Eigen::Vector3f hi, int material) {
  const Eigen::Vector3f d = hi - lo;
  const Eigen::Vector3f X(d.x(), 0, 0), Y(0, d.y(), 0), Z(0, 0, d.z());
  add_quad(m, lo, Y, X, material);       // bottom (down)
  add_quad(m, lo + Z, X, Y, material);   // top (up)
  add_quad(m, lo, X, Z, material);       // -y
  add_quad(m, lo + Y, Z, X, material);   // +y
  add_quad(m, lo, Z, Y, material);       // -x
  add_quad(m, lo + X, Y, Z, material);   // +x
}

// A closed rectangular room: inner floor [0, w] x [0, d], walls 0.1 m thick and 2.5 m high around it, a ceiling (so
// every camera ray hits something, as in real scans). The floor's west half is `floor_a`, the east half `floor_b`
// (for the floor_material covariate).
inline scene::Mesh box_room(float w, float d, const std::string& floor_a = "floor_wood",
                            const std::string& floor_b = "floor_wood") {
  scene::Mesh m;
  m.source = "test:box_room";
  const int fa = add_material(m, floor_a, {0.6f, 0.5f, 0.3f});
  const int fb = add_material(m, floor_b, {0.3f, 0.3f, 0.35f});
  const int wall = add_material(m, "wall_paint", {0.9f, 0.9f, 0.85f});
  add_quad(m, {-0.1f, -0.1f, 0.0f}, {w / 2 + 0.1f, 0, 0}, {0, d + 0.2f, 0}, fa);
  add_quad(m, {w / 2, -0.1f, 0.0f}, {w / 2 + 0.1f, 0, 0}, {0, d + 0.2f, 0}, fb);
  const float t = 0.1f, h = 2.5f;
  const int ceiling = add_material(m, "ceiling_paint", {0.95f, 0.95f, 0.95f});
  add_quad(m, {-t, -t, h}, {0, d + 2 * t, 0}, {w + 2 * t, 0, 0}, ceiling);  // faces down
  add_box(m, {-t, -t, 0}, {w + t, 0, h}, wall);
  add_box(m, {-t, d, 0}, {w + t, d + t, h}, wall);
  add_box(m, {-t, 0, 0}, {0, d, h}, wall);
  add_box(m, {w, 0, 0}, {w + t, d, h}, wall);
  return m;
}

}  // namespace ans::sim::testing
