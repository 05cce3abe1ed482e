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

struct ShadeTexture {
  int width = 0, height = 0;
  std::vector<uint8_t> rgb;  // top row first
};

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
  std::vector<uint32_t> corner_rgba;   // [3t + k]: material base colour x vertex colour of corner k, RGBA8
  std::vector<uint16_t> tri_material;  // material index
  std::vector<int16_t> tri_texture;    // texture index or -1; empty when no triangle is textured
  std::vector<float> corner_uv;        // [6t + 2k]: u, v of corner k; empty when no triangle is textured
  std::vector<ShadeTexture> textures;
};

}  // namespace ans::render
