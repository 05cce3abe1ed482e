#pragma once
// Internal to server/render: the packet shader (albedo x texture x headlight), inline next to the tile loop.
// UV convention: (0, 0) is the bottom-left corner of the image (OpenGL/assimp), (1, 1) the top-right; wrap repeat.
#include <algorithm>
#include <cmath>
#include <cstdint>

#include "server/render/render_scene_data.h"
#include "server/render/renderer.h"

namespace ans::render {

// floor() for |x| < 2^31 that GCC vectorises (truncate, then step down for negatives); std::floor stays scalar.
inline float floor_lane(float x) {
  const float t = static_cast<float>(static_cast<int32_t>(x));
  return t - static_cast<float>(t > x);
}

// Starts loading the shading records of a packet's hit triangles, to be shaded one tile later.
inline void prefetch_shading(const RenderScene::Data& s, const RTCRayHit16& rh) {
  const char* base = s.textured ? reinterpret_cast<const char*>(s.tri_tex.data())
                                : reinterpret_cast<const char*>(s.tri.data());
  const size_t stride = s.textured ? sizeof(TriShadeTex) : sizeof(TriShade);
  for (int k = 0; k < 16; ++k) {
    const size_t prim = rh.hit.geomID[k] != RTC_INVALID_GEOMETRY_ID ? rh.hit.primID[k] : 0;  // no branch
    // GCC 12 drops __builtin_prefetch / _mm_prefetch here (checked in the object code), so say it in asm.
    asm volatile("prefetcht0 %0" : : "m"(base[prim * stride]));
  }
}

// The same shader in AVX-512 (shade_avx512.cpp), used where the CPU has AVX-512 F/BW/DQ/VL (cpu_has_avx512) unless
// ANS_RENDER_PORTABLE_SHADER=1.
void shade_packet_avx512(const RenderScene::Data& s, const RTCRayHit16& rh, uint8_t rgb[48]);
bool cpu_has_avx512();

// Shades the 16 lanes of a packet into rgb[3k + c]; lanes that missed (or are invalid) come out black. Written as
// a gather of per-lane inputs followed by branch-free lane loops (vectorised by the compiler), because per-lane
// branches and scalar maths cost about as much as the ray traversal itself.
// The clone's ifunc resolver runs during relocation, before a sanitizer's runtime is up, and its instrumented
// prologue crashes there: sanitizer builds take the default clone only.
#if defined(__SANITIZE_THREAD__) || defined(__SANITIZE_ADDRESS__)
#define ANS_SHADE_CLONES
#else
#define ANS_SHADE_CLONES __attribute__((target_clones("arch=x86-64-v3", "default")))  // AVX2 at load time, SSE2 fallback
#endif
ANS_SHADE_CLONES
inline void shade_packet(const RenderScene::Data& s, const RTCRayHit16& rh, uint8_t rgb[48]) {
  alignas(64) uint32_t c0[16], c1[16], c2[16];
  alignas(64) int32_t slot[16] = {};
  alignas(64) float nx[16], ny[16], nz[16], hitf[16], uv[6][16];
  for (int k = 0; k < 16; ++k) {
    const bool hit = rh.hit.geomID[k] != RTC_INVALID_GEOMETRY_ID;
    const size_t prim = hit ? rh.hit.primID[k] : 0;
    if (s.textured) {  // loop-invariant: one record (one cache line) per hit
      const TriShadeTex& tri = s.tri_tex[prim];
      c0[k] = hit ? tri.rgba[0] : 0u;
      c1[k] = hit ? tri.rgba[1] : 0u;
      c2[k] = hit ? tri.rgba[2] : 0u;
      slot[k] = hit ? tri.texture_slot : 0;
      for (int j = 0; j < 6; ++j) uv[j][k] = tri.uv[j];
    } else {
      const TriShade& tri = s.tri[prim];
      c0[k] = hit ? tri.rgba[0] : 0u;
      c1[k] = hit ? tri.rgba[1] : 0u;
      c2[k] = hit ? tri.rgba[2] : 0u;
    }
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
  int32_t any_slot = 0;  // a packet with no textured lane (painted walls, misses) skips the sampler below
  for (int k = 0; k < 16; ++k) any_slot |= slot[k];
  if (s.textured && any_slot != 0) {
    // Bilinear, wrap repeat, texel centres at (i + 0.5) / size, UV (0, 0) = bottom-left. Untextured lanes sample
    // the white slot 0, so every loop below is branch-free.
    alignas(64) int32_t off[16], tw[16], th[16];
    alignas(64) float tu[16], tv[16];
    for (int k = 0; k < 16; ++k) {
      off[k] = s.tex_offset[slot[k]];
      tw[k] = s.tex_width[slot[k]];
      th[k] = s.tex_height[slot[k]];
    }
    for (int k = 0; k < 16; ++k) {
      const float bu = hitf[k] * rh.hit.u[k], bv = hitf[k] * rh.hit.v[k], bw = hitf[k] - bu - bv;
      // Wrap repeat makes only the fraction matter; the clamp keeps floor_lane's int conversion in range.
      tu[k] = std::clamp(bw * uv[0][k] + bu * uv[2][k] + bv * uv[4][k], -1e6f, 1e6f);
      tv[k] = std::clamp(bw * uv[1][k] + bu * uv[3][k] + bv * uv[5][k], -1e6f, 1e6f);
    }
    alignas(64) int32_t i00[16], i01[16], i10[16], i11[16];
    alignas(64) float fx[16], fy[16];
    for (int k = 0; k < 16; ++k) {
      const float u = tu[k] - floor_lane(tu[k]), v = tv[k] - floor_lane(tv[k]);
      const float x = u * static_cast<float>(tw[k]) - 0.5f;
      const float y = (1.0f - v) * static_cast<float>(th[k]) - 0.5f;  // rows are stored top first
      const float xf = floor_lane(x), yf = floor_lane(y);
      fx[k] = x - xf;
      fy[k] = y - yf;
      int x0 = static_cast<int>(xf), y0 = static_cast<int>(yf);  // in [-1, size - 1]
      x0 += tw[k] * static_cast<int>(x0 < 0);  // arithmetic, not ?:, so the loop stays branch-free
      y0 += th[k] * static_cast<int>(y0 < 0);
      const int x1 = (x0 + 1) * static_cast<int>(x0 + 1 < tw[k]), y1 = (y0 + 1) * static_cast<int>(y0 + 1 < th[k]);
      i00[k] = off[k] + y0 * tw[k] + x0;
      i01[k] = off[k] + y0 * tw[k] + x1;
      i10[k] = off[k] + y1 * tw[k] + x0;
      i11[k] = off[k] + y1 * tw[k] + x1;
    }
    const uint32_t* texels = s.texels.data();
    for (int k = 0; k < 16; ++k) {
      const uint32_t t00 = texels[i00[k]], t01 = texels[i01[k]], t10 = texels[i10[k]], t11 = texels[i11[k]];
      const float w00 = (1 - fx[k]) * (1 - fy[k]), w01 = fx[k] * (1 - fy[k]), w10 = (1 - fx[k]) * fy[k],
                  w11 = fx[k] * fy[k];
      for (int c = 0; c < 3; ++c) {
        const int sh = 8 * c;
        const float texel = w00 * static_cast<float>((t00 >> sh) & 0xFF) + w01 * static_cast<float>((t01 >> sh) & 0xFF) +
                            w10 * static_cast<float>((t10 >> sh) & 0xFF) + w11 * static_cast<float>((t11 >> sh) & 0xFF);
        col[c][k] *= texel * (1.0f / 255.0f);
      }
    }
  }
  alignas(64) int32_t q[3][16];
  for (int c = 0; c < 3; ++c)
    for (int k = 0; k < 16; ++k) q[c][k] = static_cast<int32_t>(std::min(255.0f, col[c][k] * light[k] + 0.5f));
  for (int k = 0; k < 16; ++k)
    for (int c = 0; c < 3; ++c) rgb[3 * k + c] = static_cast<uint8_t>(q[c][k]);
}

}  // namespace ans::render
