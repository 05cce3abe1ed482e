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

// Shades one hit on triangle `prim` at Embree barycentrics (u, v) for a ray with direction d and geometric normal
// n (neither normalised); writes RGB8.
inline void shade_hit(const RenderScene::Data& s, unsigned prim, float bu, float bv, const float d[3],
                      const float n[3], uint8_t* rgb) {
  const float bw = 1.0f - bu - bv;
  const uint32_t c0 = s.corner_rgba[3 * prim], c1 = s.corner_rgba[3 * prim + 1], c2 = s.corner_rgba[3 * prim + 2];
  float col[3];
  for (int c = 0; c < 3; ++c) {
    const int sh = 8 * c;
    col[c] = bw * static_cast<float>((c0 >> sh) & 0xFF) + bu * static_cast<float>((c1 >> sh) & 0xFF) +
             bv * static_cast<float>((c2 >> sh) & 0xFF);
  }
  if (!s.tri_texture.empty()) {
    const int t = s.tri_texture[prim];
    if (t >= 0) {
      const float* uv = &s.corner_uv[6 * static_cast<size_t>(prim)];
      const float tu = bw * uv[0] + bu * uv[2] + bv * uv[4];
      const float tv = bw * uv[1] + bu * uv[3] + bv * uv[5];
      float texel[3];
      sample_bilinear(s.textures[t], tu, tv, texel);
      for (int c = 0; c < 3; ++c) col[c] *= texel[c];
    }
  }
  const float nd = n[0] * d[0] + n[1] * d[1] + n[2] * d[2];
  const float nn = n[0] * n[0] + n[1] * n[1] + n[2] * n[2];
  const float dd = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
  const float cosine = nn > 0.0f ? std::fabs(nd) / std::sqrt(nn * dd) : 0.0f;
  const float light = kAmbient + kHeadlight * cosine;
  for (int c = 0; c < 3; ++c) rgb[c] = static_cast<uint8_t>(std::min(255.0f, col[c] * light + 0.5f));
}

}  // namespace ans::render
