#pragma once
// One seeded generator per environment, so runs are reproducible and no state is shared between threads.
#include <cstdint>
#include <random>

namespace ans {

using Rng = std::mt19937_64;

// Derives independent, reproducible streams from (seed, stream id), e.g. one per environment.
inline Rng make_rng(uint64_t seed, uint64_t stream = 0) {
  std::seed_seq seq{static_cast<uint32_t>(seed), static_cast<uint32_t>(seed >> 32), static_cast<uint32_t>(stream),
                    static_cast<uint32_t>(stream >> 32), 0x616e73u};
  return Rng(seq);
}

}  // namespace ans
