#include "server/render/bench_scene.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "common/error.h"
#include "common/rng.h"

namespace ans::render {

namespace {

// Adds an axis-aligned box [lo, hi] whose 6 faces are each split into s x s quads, with a per-vertex colour ramp.
void add_box(scene::Mesh& m, const Eigen::Vector3f& lo, const Eigen::Vector3f& hi, int s, uint32_t material) {
  const Eigen::Vector3f ext = hi - lo;
  for (int axis = 0; axis < 3; ++axis)
    for (int side = 0; side < 2; ++side) {
      const int ua = (axis + 1) % 3, va = (axis + 2) % 3;
      const auto base = static_cast<uint32_t>(m.positions.size());
      for (int i = 0; i <= s; ++i)
        for (int j = 0; j <= s; ++j) {
          Eigen::Vector3f p = lo;
          p[axis] += side * ext[axis];
          p[ua] += ext[ua] * i / s;
          p[va] += ext[va] * j / s;
          m.positions.push_back(p);
          m.colors.push_back(Eigen::Vector3f(0.6f + 0.4f * i / s, 0.6f + 0.4f * j / s, 0.8f));
        }
      for (int i = 0; i < s; ++i)
        for (int j = 0; j < s; ++j) {
          const uint32_t a = base + i * (s + 1) + j, b = a + 1, c = a + (s + 1), d = c + 1;
          m.indices.insert(m.indices.end(), {a, c, d, a, d, b});
          m.triangle_material.insert(m.triangle_material.end(), {material, material});
        }
    }
}

}  // namespace

scene::Mesh tessellated_bench_scene(int target_triangles, uint64_t seed) {
  require(target_triangles > 0 && target_triangles <= 50'000'000,
          "bench scene: triangle count must be in [1, 50000000], got " + std::to_string(target_triangles));
  Rng rng = make_rng(seed);
  std::uniform_real_distribution<float> ux(0.5f, 13.5f), uy(0.5f, 9.5f), usize(0.3f, 1.5f), uh(0.3f, 2.0f);
  struct Box { Eigen::Vector3f lo, hi; uint32_t material; };
  std::vector<Box> boxes{{{0, 0, 0}, {14, 10, 2.6f}, 0}};
  for (int i = 0; i < 6; ++i) {  // partition walls, 10 cm thick
    const float x = ux(rng), y = uy(rng);
    boxes.push_back(i % 2 ? Box{{x, y - 2.0f, 0}, {x + 0.1f, y + 2.0f, 2.6f}, 1}
                          : Box{{x - 2.0f, y, 0}, {x + 2.0f, y + 0.1f, 2.6f}, 1});
  }
  for (int i = 0; i < 40; ++i) {
    const float x = ux(rng), y = uy(rng), sx = usize(rng), sy = usize(rng);
    boxes.push_back({{x, y, 0}, {x + sx, y + sy, uh(rng)}, 2 + static_cast<uint32_t>(i % 3)});
  }
  const int s = std::max(1, static_cast<int>(std::lround(std::sqrt(target_triangles / (12.0 * boxes.size())))));
  scene::Mesh m;
  m.source = "bench:tessellated_" + std::to_string(target_triangles);
  m.materials = {{"shell", {0.8f, 0.75f, 0.7f}, -1}, {"wall_paint", {0.9f, 0.9f, 0.85f}, -1},
                 {"furniture_wood", {0.6f, 0.4f, 0.2f}, -1}, {"furniture_fabric", {0.3f, 0.4f, 0.7f}, -1},
                 {"furniture_metal", {0.7f, 0.7f, 0.75f}, -1}};
  for (const auto& b : boxes) add_box(m, b.lo, b.hi, s, b.material);
  return m;
}

}  // namespace ans::render
