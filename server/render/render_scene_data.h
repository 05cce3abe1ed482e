#pragma once
// Internal to server/render: what a committed RenderScene holds. Everything the shader touches per hit is a flat
// per-triangle array indexed by Embree's primID, so shading is a few cache lines per pixel.
#include <embree3/rtcore.h>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "server/render/render_device.h"
#include "server/render/render_scene.h"

namespace ans::render {

// What the shader reads per hit triangle, in one 16-byte record (four per cache line) instead of several arrays.
struct alignas(16) TriShade {
  uint32_t rgba[3];        // corner k: material base colour x vertex colour, RGBA8
  uint16_t texture_slot;   // 0 = untextured (see Data::texels), else Mesh texture index + 1
  uint16_t material;       // material index
};
static_assert(sizeof(TriShade) == 16);

// The same plus the corner UVs, for textured scenes: one 64-byte record per triangle, so shading a hit costs one
// cache miss instead of two (measured: the misses, not the maths, dominate shading on 50k-triangle scenes).
struct alignas(64) TriShadeTex {
  uint32_t rgba[3];
  uint16_t texture_slot;
  uint16_t material;
  float uv[6];  // u, v of corner k at [2k], [2k + 1]
  // The slot's place in Data::texels, copied here so the AVX-512 shader gathers them with the record, not from
  // the per-slot arrays in a second, dependent gather. Slot 0 (untextured): 0, 1, 1.
  int32_t tex_offset, tex_width, tex_height;
};
static_assert(sizeof(TriShadeTex) == 64);

struct RenderScene::Data {
  std::shared_ptr<RenderDevice> device;
  RTCScene scene = nullptr;
  std::string source;
  Eigen::Vector3f bounds_min{0, 0, 0}, bounds_max{0, 0, 0};
  double build_ms = 0.0;
  size_t material_count = 0;

  // Geometry buffers shared with Embree (rtcSetSharedGeometryBuffer): we own them, Embree reads them.
  std::vector<float> vertices;     // x, y, z, pad per vertex: 16-byte stride, so Embree's SIMD loads stay in bounds
  std::vector<uint32_t> indices;   // 3 per triangle

  // Shading, per triangle t:
  std::vector<TriShade> tri;           // per triangle
  bool textured = false;               // some triangle is textured: the fields below are filled
  // Textures. Slot 0 is a 1x1 white texture that untextured triangles use, so the sampler runs branch-free over
  // all 16 lanes; slot i + 1 is Mesh::textures[i].
  std::vector<TriShadeTex> tri_tex;    // per triangle
  std::vector<uint32_t> texels;        // every slot's texels, RGBA8, row-major, top row first
  std::vector<int32_t> tex_offset, tex_width, tex_height;  // per slot
};

}  // namespace ans::render
