#pragma once
// A deterministic weights-like blob of 2.5 chunks (idl/weights.idl: 256 KiB chunks) for version v.
#include <cstdint>
#include <string>

namespace ans::test {

inline std::string blob_for(std::uint64_t v) {
  std::string b(262144 * 2 + 131072 + static_cast<std::size_t>(v), '\0');
  std::uint64_t x = 0x9e3779b97f4a7c15ull * (v + 1);
  for (auto& ch : b) {
    x ^= x << 13, x ^= x >> 7, x ^= x << 17;
    ch = static_cast<char>(x & 0xff);
  }
  return b;
}

}  // namespace ans::test
