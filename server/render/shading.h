#pragma once
// Internal to server/render: the per-hit shader and the texture sampler, inline so the tile loop can inline them.
// UV convention: (0, 0) is the bottom-left corner of the image (OpenGL/assimp), (1, 1) the top-right; wrap repeat.
#include <algorithm>
#include <cmath>
#include <cstdint>

#include "server/render/render_scene_data.h"
#include "server/render/renderer.h"

namespace ans::render {

// Bilinear sample of an RGB8 texture at (u, v), wrap repeat, texel centres at (i + 0.5) / size. Returns 0..1.
inline void sample_bilinear(const ShadeTexture& tex, float u, float v, float out[3]) {
  u -= std::floor(u);
  v -= std::floor(v);
  const float x = u * tex.width - 0.5f;
  const float y = (1.0f - v) * tex.height - 0.5f;  // rows are stored top first
  const float xf = std::floor(x), yf = std::floor(y);
  const float fx = x - xf, fy = y - yf;
  auto wrap = [](int i, int n) { return i < 0 ? i + n : (i >= n ? i - n : i); };
  const int x0 = wrap(static_cast<int>(xf), tex.width), x1 = wrap(static_cast<int>(xf) + 1, tex.width);
  const int y0 = wrap(static_cast<int>(yf), tex.height), y1 = wrap(static_cast<int>(yf) + 1, tex.height);
  const uint8_t* p00 = &tex.rgb[(static_cast<size_t>(y0) * tex.width + x0) * 3];
  const uint8_t* p01 = &tex.rgb[(static_cast<size_t>(y0) * tex.width + x1) * 3];
  const uint8_t* p10 = &tex.rgb[(static_cast<size_t>(y1) * tex.width + x0) * 3];
  const uint8_t* p11 = &tex.rgb[(static_cast<size_t>(y1) * tex.width + x1) * 3];
  const float w00 = (1 - fx) * (1 - fy), w01 = fx * (1 - fy), w10 = (1 - fx) * fy, w11 = fx * fy;
  for (int c = 0; c < 3; ++c)
    out[c] = (w00 * p00[c] + w01 * p01[c] + w10 * p10[c] + w11 * p11[c]) * (1.0f / 255.0f);
}

// Shades the 16 lanes of a packet into rgb[3k + c]; lanes that missed (or are invalid) come out black. Written as
// gather -> branch-free lane loops (vectorised by the compiler) -> rare texture path, because per-lane branches and
// scalar maths cost as much as the ray traversal itself.
__attribute__((target_clones("arch=x86-64-v3", "default"))) inline void shade_packet(const RenderScene::Data& s, const RTCRayHit16& rh, uint8_t rgb[48]) {
  alignas(64) uint32_t c0[16], c1[16], c2[16];
  alignas(64) float nx[16], ny[16], nz[16], hitf[16];
  for (int k = 0; k < 16; ++k) {
    const bool hit = rh.hit.geomID[k] != RTC_INVALID_GEOMETRY_ID;
    const size_t prim = hit ? rh.hit.primID[k] : 0;
    c0[k] = hit ? s.corner_rgba[3 * prim] : 0u;
    c1[k] = hit ? s.corner_rgba[3 * prim + 1] : 0u;
    c2[k] = hit ? s.corner_rgba[3 * prim + 2] : 0u;
    nx[k] = hit ? rh.hit.Ng_x[k] : 0.0f;  // misses carry no normal; keep NaNs out of the lane maths
    ny[k] = hit ? rh.hit.Ng_y[k] : 0.0f;
    nz[k] = hit ? rh.hit.Ng_z[k] : 1.0f;
    hitf[k] = hit ? 1.0f : 0.0f;
  }
  alignas(64) float col[3][16], light[16];
  for (int k = 0; k < 16; ++k) {
    const float bu = hitf[k] * rh.hit.u[k], bv = hitf[k] * rh.hit.v[k], bw = hitf[k] - bu - bv;
    for (int c = 0; c < 3; ++c) {
      const int sh = 8 * c;
      col[c][k] = bw * static_cast<float>((c0[k] >> sh) & 0xFF) + bu * static_cast<float>((c1[k] >> sh) & 0xFF) +
                  bv * static_cast<float>((c2[k] >> sh) & 0xFF);
    }
    const float dx = rh.ray.dir_x[k], dy = rh.ray.dir_y[k], dz = rh.ray.dir_z[k];
    const float nd = nx[k] * dx + ny[k] * dy + nz[k] * dz;
    const float nn = nx[k] * nx[k] + ny[k] * ny[k] + nz[k] * nz[k];
    const float dd = dx * dx + dy * dy + dz * dz;
    light[k] = kAmbient + kHeadlight * (std::fabs(nd) / std::sqrt(nn * dd));
  }
  if (!s.tri_texture.empty()) {
    for (int k = 0; k < 16; ++k) {
      if (hitf[k] == 0.0f) continue;
      const size_t prim = rh.hit.primID[k];
      const int t = s.tri_texture[prim];
      if (t < 0) continue;
      const float bu = rh.hit.u[k], bv = rh.hit.v[k], bw = 1.0f - bu - bv;
      const float* uv = &s.corner_uv[6 * prim];
      float texel[3];
      sample_bilinear(s.textures[t], bw * uv[0] + bu * uv[2] + bv * uv[4], bw * uv[1] + bu * uv[3] + bv * uv[5],
                      texel);
      for (int c = 0; c < 3; ++c) col[c][k] *= texel[c];
    }
  }
  for (int k = 0; k < 16; ++k)
    for (int c = 0; c < 3; ++c) rgb[3 * k + c] = static_cast<uint8_t>(std::min(255.0f, col[c][k] * light[k] + 0.5f));
}

}  // namespace ans::render
