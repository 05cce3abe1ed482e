#pragma once
// How simulator readings become wire values (idl/step.idl) and back, in one place: the server encodes with it, and
// the in-process runner passes its readings through the same rounding, so an agent stack sees bit-identical
// inputs whether it runs next to the simulator or behind DDS. Plain C++, no DDS.
#include <cmath>
#include <cstdint>
#include <span>

#include "common/geometry.h"

namespace ans::service::codec {

// Depth: metres (0 = no return) <-> uint16 millimetres (0 = no return; saturates at 65.535 m), rounded to the
// nearest millimetre, ties to even (what std::nearbyint gives in the default rounding mode).
// Branch-free and without the libm call so the loops below vectorise: std::nearbyint was a nearbyintf@plt call
// per pixel, ~16k per frame on the server's fill path (docs/DDS.md, "Where the CPU goes"). Adding and removing
// 2^23 rounds a float in [0, 2^23) to an integer in the current (round-to-nearest-even) mode; anything larger
// saturates anyway. Needs IEEE float semantics: no -ffast-math on this header's users.
inline std::uint16_t depth_to_mm(float depth_m) {
  constexpr float kRound = 8388608.0f;  // 2^23
  const float x = depth_m * 1000.0f;
  const float mm = (x + kRound) - kRound;
  const float clamped = mm < 65535.0f ? mm : 65535.0f;
  return depth_m > 0.0f ? static_cast<std::uint16_t>(clamped) : std::uint16_t{0};  // also NaN -> 0
}
inline float mm_to_depth(std::uint16_t mm) { return static_cast<float>(mm) * 0.001f; }

inline void encode_depth(std::span<const float> depth_m, std::span<std::uint16_t> out_mm) {
  for (std::size_t i = 0; i < depth_m.size(); ++i) out_mm[i] = depth_to_mm(depth_m[i]);
}
inline void decode_depth(std::span<const std::uint16_t> mm, std::span<float> out_m) {
  for (std::size_t i = 0; i < mm.size(); ++i) out_m[i] = mm_to_depth(mm[i]);
}
// The round trip an in-process depth image takes through the wire format.
inline void round_trip_depth(std::span<const float> depth_m, std::span<float> out_m) {
  for (std::size_t i = 0; i < depth_m.size(); ++i) out_m[i] = mm_to_depth(depth_to_mm(depth_m[i]));
}

// Odometry travels as three floats.
struct WirePose {
  float x = 0.0f, y = 0.0f, theta = 0.0f;
};
inline WirePose to_wire(const Pose2& p) {
  return {static_cast<float>(p.x), static_cast<float>(p.y), static_cast<float>(p.theta)};
}
inline Pose2 from_wire(float x, float y, float theta) { return Pose2{x, y, theta}; }
inline Pose2 round_trip(const Pose2& p) {
  const WirePose w = to_wire(p);
  return from_wire(w.x, w.y, w.theta);
}

// Egocentric projection: 2 x V x V floats (1 = set) <-> bits, cell i = bit (i % 8) of byte i / 8.
inline void pack_bits(std::span<const float> cells, std::span<std::uint8_t> out) {
  for (std::size_t b = 0; b < out.size(); ++b) out[b] = 0;
  for (std::size_t i = 0; i < cells.size() && i / 8 < out.size(); ++i)
    if (cells[i] > 0.5f) out[i / 8] = static_cast<std::uint8_t>(out[i / 8] | (1u << (i % 8)));
}
inline void unpack_bits(std::span<const std::uint8_t> bits, std::span<float> out) {
  for (std::size_t i = 0; i < out.size(); ++i) out[i] = (bits[i / 8] >> (i % 8)) & 1u ? 1.0f : 0.0f;
}

}  // namespace ans::service::codec
