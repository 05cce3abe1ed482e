#pragma once
// Tiny inline scenes for the nav tests: axis-aligned boxes and rooms, z up, metres.
#include "server/scene/mesh.h"

namespace ans::nav::test {

// A closed axis-aligned box (12 triangles, outward winding).
inline scene::Mesh box(const Eigen::Vector3f& lo, const Eigen::Vector3f& hi, const std::string& name = "box") {
  scene::Mesh m;
  m.source = "inline:" + name;
  for (int i = 0; i < 8; ++i) {
    m.positions.push_back({(i & 1) ? hi.x() : lo.x(), (i & 2) ? hi.y() : lo.y(), (i & 4) ? hi.z() : lo.z()});
  }
  const uint32_t q[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& f : q) {
    for (uint32_t k : {f[0], f[1], f[2], f[0], f[2], f[3]}) m.indices.push_back(k);
    m.triangle_material.push_back(0);
    m.triangle_material.push_back(0);
  }
  m.materials.push_back({name, {0.8f, 0.8f, 0.8f}, -1});
  return m;
}

// A floor quad at height z over [x0, x1] x [y0, y1] (two upward triangles).
inline scene::Mesh floor_quad(float x0, float y0, float x1, float y1, float z) {
  scene::Mesh m;
  m.source = "inline:floor";
  m.positions = {{x0, y0, z}, {x1, y0, z}, {x1, y1, z}, {x0, y1, z}};
  m.indices = {0, 1, 2, 0, 2, 3};
  m.triangle_material = {0, 0};
  m.materials.push_back({"floor", {0.5f, 0.5f, 0.5f}, -1});
  return m;
}

// A closed room: floor [0, w] x [0, d] at z, 2.5 m walls of thickness t outside it.
inline scene::Mesh box_room(float w, float d, float z = 0.0f, float t = 0.1f) {
  scene::Mesh m = floor_quad(0, 0, w, d, z);
  m.source = "inline:box_room";
  const float h = z + 2.5f;
  m.append(box({-t, -t, z}, {0, d + t, h}, "wall"));
  m.append(box({w, -t, z}, {w + t, d + t, h}, "wall"));
  m.append(box({0, -t, z}, {w, 0, h}, "wall"));
  m.append(box({0, d, z}, {w, d + t, h}, "wall"));
  return m;
}

}  // namespace ans::nav::test
