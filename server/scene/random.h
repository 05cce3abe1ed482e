#pragma once
// Portable draws for the procedural generator: std:: distributions are implementation-defined, these are not, so a
// seed gives the same scene with any standard library.
#include <cstdint>
#include <vector>

#include "common/rng.h"

namespace ans::scene {

inline double uniform01(Rng& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }
inline double uniform(Rng& rng, double lo, double hi) { return lo + (hi - lo) * uniform01(rng); }
inline bool chance(Rng& rng, double p) { return uniform01(rng) < p; }
// Integer in [lo, hi] (inclusive).
inline int uniform_int(Rng& rng, int lo, int hi) {
  return lo + static_cast<int>(rng() % static_cast<uint64_t>(hi - lo + 1));
}
template <typename T>
const T& pick(Rng& rng, const std::vector<T>& v) {
  return v[static_cast<size_t>(uniform_int(rng, 0, static_cast<int>(v.size()) - 1))];
}

// splitmix64: decorrelates nearby seeds.
inline uint64_t mix64(uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

}  // namespace ans::scene
