// The packet shader of shading.h in AVX-512: the 16 lanes of a packet are one register. The portable shader
// collects each lane's record fields with scalar loads into stack arrays and reads them back as vectors, which
// stalls on store-to-load forwarding; here each field is one masked gather straight into a register. Same maths,
// same operation order as shade_packet (FMA contraction may differ in the last bit, as between its two clones).
// GCC 12 warns "'__Y' is used uninitialized" inside its own intrinsics (_mm512_undefined_* as the pass-through of
// unmasked operations): a known false positive, silenced for this file only.
#pragma GCC diagnostic ignored "-Wuninitialized"
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <immintrin.h>

#include <cstdint>

#include "server/render/shading.h"

#define ANS_AVX512 __attribute__((target("avx512f,avx512bw,avx512dq,avx512vl")))
#define ANS_AVX512_INLINE ANS_AVX512 __attribute__((always_inline)) inline

namespace ans::render {
namespace {

template <int kShift>
ANS_AVX512_INLINE __m512 channel(__m512i rgba) {
  return _mm512_cvtepi32_ps(_mm512_and_si512(_mm512_srli_epi32(rgba, kShift), _mm512_set1_epi32(0xFF)));
}

ANS_AVX512_INLINE __m512 floor16(__m512 x) { return _mm512_roundscale_ps(x, _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC); }

ANS_AVX512_INLINE __m512i gather(__m512i src, __mmask16 mask, __m512i dword_index, int field, const void* base) {
  return _mm512_mask_i32gather_epi32(src, mask, _mm512_add_epi32(dword_index, _mm512_set1_epi32(field)), base, 4);
}

// Bilinear weight of one texel's channel.
template <int kShift>
ANS_AVX512_INLINE __m512 bilinear(__m512i t00, __m512i t01, __m512i t10, __m512i t11, __m512 w00, __m512 w01,
                                  __m512 w10, __m512 w11) {
  __m512 v = _mm512_mul_ps(w00, channel<kShift>(t00));
  v = _mm512_fmadd_ps(w01, channel<kShift>(t01), v);
  v = _mm512_fmadd_ps(w10, channel<kShift>(t10), v);
  return _mm512_fmadd_ps(w11, channel<kShift>(t11), v);
}

// pshufb masks that interleave three 16-byte planes (r, g, b) into 48 bytes r0 g0 b0 r1 ...: mask[block][plane].
struct InterleaveMasks {
  alignas(16) int8_t m[3][3][16];
  constexpr InterleaveMasks() : m{} {
    for (int block = 0; block < 3; ++block)
      for (int plane = 0; plane < 3; ++plane)
        for (int j = 0; j < 16; ++j) {
          const int g = 16 * block + j;
          m[block][plane][j] = static_cast<int8_t>(g % 3 == plane ? g / 3 : -128);
        }
  }
};
constexpr InterleaveMasks kInterleave;

}  // namespace

ANS_AVX512 void shade_packet_avx512(const RenderScene::Data& s, const RTCRayHit16& rh, uint8_t rgb[48]) {
  const __m512i zero_i = _mm512_setzero_si512(), one_i = _mm512_set1_epi32(1);
  const __m512 zero = _mm512_setzero_ps(), one = _mm512_set1_ps(1.0f);
  const __mmask16 hit = _mm512_cmpneq_epi32_mask(_mm512_loadu_si512(rh.hit.geomID),
                                                 _mm512_set1_epi32(static_cast<int>(RTC_INVALID_GEOMETRY_ID)));
  // Misses read triangle 0 (always in range) with their mask off, so they gather zeros.
  const __m512i prim = _mm512_maskz_loadu_epi32(hit, rh.hit.primID);
  const void* base = s.textured ? static_cast<const void*>(s.tri_tex.data()) : static_cast<const void*>(s.tri.data());
  const __m512i rec = _mm512_slli_epi32(prim, s.textured ? 4 : 2);  // record index in dwords (64 or 16 bytes)
  const __m512i c0 = gather(zero_i, hit, rec, 0, base), c1 = gather(zero_i, hit, rec, 1, base),
                c2 = gather(zero_i, hit, rec, 2, base);
  const __m512 hitf = _mm512_mask_blend_ps(hit, zero, one);
  const __m512 bu = _mm512_maskz_loadu_ps(hit, rh.hit.u), bv = _mm512_maskz_loadu_ps(hit, rh.hit.v);
  const __m512 bw = _mm512_sub_ps(_mm512_sub_ps(hitf, bu), bv);
  auto albedo = [&](__m512 x0, __m512 x1, __m512 x2) ANS_AVX512 {
    return _mm512_fmadd_ps(bv, x2, _mm512_fmadd_ps(bu, x1, _mm512_mul_ps(bw, x0)));
  };
  __m512 r = albedo(channel<0>(c0), channel<0>(c1), channel<0>(c2));
  __m512 g = albedo(channel<8>(c0), channel<8>(c1), channel<8>(c2));
  __m512 b = albedo(channel<16>(c0), channel<16>(c1), channel<16>(c2));

  // Headlight; misses carry no normal, so they get (0, 0, 1) to keep NaNs out.
  const __m512 nx = _mm512_maskz_loadu_ps(hit, rh.hit.Ng_x), ny = _mm512_maskz_loadu_ps(hit, rh.hit.Ng_y);
  const __m512 nz = _mm512_mask_loadu_ps(one, hit, rh.hit.Ng_z);
  const __m512 dx = _mm512_loadu_ps(rh.ray.dir_x), dy = _mm512_loadu_ps(rh.ray.dir_y), dz = _mm512_loadu_ps(rh.ray.dir_z);
  const __m512 nd = _mm512_fmadd_ps(nz, dz, _mm512_fmadd_ps(ny, dy, _mm512_mul_ps(nx, dx)));
  const __m512 nn = _mm512_fmadd_ps(nz, nz, _mm512_fmadd_ps(ny, ny, _mm512_mul_ps(nx, nx)));
  const __m512 dd = _mm512_fmadd_ps(dz, dz, _mm512_fmadd_ps(dy, dy, _mm512_mul_ps(dx, dx)));
  const __m512 light = _mm512_fmadd_ps(_mm512_set1_ps(kHeadlight),
                                       _mm512_div_ps(_mm512_abs_ps(nd), _mm512_sqrt_ps(_mm512_mul_ps(nn, dd))),
                                       _mm512_set1_ps(kAmbient));

  if (s.textured) {
    const __m512i slot = _mm512_and_si512(gather(zero_i, hit, rec, 3, base), _mm512_set1_epi32(0xFFFF));
    const __mmask16 textured = _mm512_test_epi32_mask(slot, slot);
    if (textured) {  // a packet with no textured lane (painted walls, misses) skips the sampler
      // Untextured lanes sample the white texel of slot 0 (offset 0, 1 x 1), so the maths below is branch-free.
      const __m512i off = gather(zero_i, hit, rec, 10, base), tw = gather(one_i, hit, rec, 11, base),
                    th = gather(one_i, hit, rec, 12, base);
      auto uv = [&](int field) ANS_AVX512 { return _mm512_castsi512_ps(gather(zero_i, hit, rec, field, base)); };
      const __m512 lim = _mm512_set1_ps(1e6f);
      auto interp = [&](__m512 a0, __m512 a1, __m512 a2) ANS_AVX512 {
        const __m512 t = _mm512_fmadd_ps(bv, a2, _mm512_fmadd_ps(bu, a1, _mm512_mul_ps(bw, a0)));
        return _mm512_max_ps(_mm512_min_ps(t, lim), _mm512_sub_ps(zero, lim));
      };
      const __m512 tu = interp(uv(4), uv(6), uv(8)), tv = interp(uv(5), uv(7), uv(9));
      const __m512 u = _mm512_sub_ps(tu, floor16(tu)), v = _mm512_sub_ps(tv, floor16(tv));
      const __m512 half = _mm512_set1_ps(0.5f);
      const __m512 x = _mm512_fmsub_ps(u, _mm512_cvtepi32_ps(tw), half);
      const __m512 y = _mm512_fmsub_ps(_mm512_sub_ps(one, v), _mm512_cvtepi32_ps(th), half);  // rows top first
      const __m512 xf = floor16(x), yf = floor16(y);
      const __m512 fx = _mm512_sub_ps(x, xf), fy = _mm512_sub_ps(y, yf);
      __m512i x0 = _mm512_cvttps_epi32(xf), y0 = _mm512_cvttps_epi32(yf);  // in [-1, size - 1]
      x0 = _mm512_mask_add_epi32(x0, _mm512_cmplt_epi32_mask(x0, zero_i), x0, tw);
      y0 = _mm512_mask_add_epi32(y0, _mm512_cmplt_epi32_mask(y0, zero_i), y0, th);
      __m512i x1 = _mm512_add_epi32(x0, one_i), y1 = _mm512_add_epi32(y0, one_i);
      x1 = _mm512_maskz_mov_epi32(_mm512_cmplt_epi32_mask(x1, tw), x1);
      y1 = _mm512_maskz_mov_epi32(_mm512_cmplt_epi32_mask(y1, th), y1);
      const __m512i row0 = _mm512_add_epi32(off, _mm512_mullo_epi32(y0, tw));
      const __m512i row1 = _mm512_add_epi32(off, _mm512_mullo_epi32(y1, tw));
      const uint32_t* texels = s.texels.data();
      const __m512i t00 = _mm512_i32gather_epi32(_mm512_add_epi32(row0, x0), texels, 4);
      const __m512i t01 = _mm512_i32gather_epi32(_mm512_add_epi32(row0, x1), texels, 4);
      const __m512i t10 = _mm512_i32gather_epi32(_mm512_add_epi32(row1, x0), texels, 4);
      const __m512i t11 = _mm512_i32gather_epi32(_mm512_add_epi32(row1, x1), texels, 4);
      const __m512 gx = _mm512_sub_ps(one, fx), gy = _mm512_sub_ps(one, fy);
      const __m512 w00 = _mm512_mul_ps(gx, gy), w01 = _mm512_mul_ps(fx, gy), w10 = _mm512_mul_ps(gx, fy),
                   w11 = _mm512_mul_ps(fx, fy);
      const __m512 k = _mm512_set1_ps(1.0f / 255.0f);
      r = _mm512_mul_ps(r, _mm512_mul_ps(bilinear<0>(t00, t01, t10, t11, w00, w01, w10, w11), k));
      g = _mm512_mul_ps(g, _mm512_mul_ps(bilinear<8>(t00, t01, t10, t11, w00, w01, w10, w11), k));
      b = _mm512_mul_ps(b, _mm512_mul_ps(bilinear<16>(t00, t01, t10, t11, w00, w01, w10, w11), k));
    }
  }

  const __m512 max = _mm512_set1_ps(255.0f), half = _mm512_set1_ps(0.5f);
  auto quantize = [&](__m512 c) ANS_AVX512 {
    return _mm512_cvtepi32_epi8(_mm512_cvttps_epi32(_mm512_min_ps(max, _mm512_fmadd_ps(c, light, half))));
  };
  const __m128i pr = quantize(r), pg = quantize(g), pb = quantize(b);
  for (int block = 0; block < 3; ++block) {
    const auto* m = kInterleave.m[block];
    const __m128i out =
        _mm_or_si128(_mm_or_si128(_mm_shuffle_epi8(pr, _mm_load_si128(reinterpret_cast<const __m128i*>(m[0]))),
                                  _mm_shuffle_epi8(pg, _mm_load_si128(reinterpret_cast<const __m128i*>(m[1])))),
                     _mm_shuffle_epi8(pb, _mm_load_si128(reinterpret_cast<const __m128i*>(m[2]))));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(rgb + 16 * block), out);
  }
}

bool cpu_has_avx512() {
  __builtin_cpu_init();
  return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw") &&
         __builtin_cpu_supports("avx512dq") && __builtin_cpu_supports("avx512vl");
}

}  // namespace ans::render
