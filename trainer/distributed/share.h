#pragma once
// Which rank of a data-parallel trainer trains a sample: every rank reads every worker's samples and keeps the
// episodes that hash to it, so the ranks share the work out without talking. A whole episode goes to one rank
// (SLAM pairs, local-policy sequences with their GRU state and PPO columns are runs of one stream's consecutive
// samples); over many episodes each rank gets about 1/N of them. Plain C++.
#include <cstdint>
#include <string_view>

namespace ans::trainer {

inline int rank_of_episode(std::string_view worker, std::uint32_t env, std::uint64_t episode, int world_size) {
  if (world_size <= 1) return 0;
  std::uint64_t h = 1469598103934665603ull;  // FNV-1a over the worker's id ...
  for (const char c : worker) h = (h ^ static_cast<unsigned char>(c)) * 1099511628211ull;
  h ^= (static_cast<std::uint64_t>(env) << 40) ^ episode;
  h += 0x9e3779b97f4a7c15ull;  // ... then splitmix64's finaliser, so consecutive episodes spread over the ranks
  h = (h ^ (h >> 30)) * 0xbf58476d1ce4e5b9ull;
  h = (h ^ (h >> 27)) * 0x94d049bb133111ebull;
  h ^= h >> 31;
  return static_cast<int>(h % static_cast<std::uint64_t>(world_size));
}

}  // namespace ans::trainer
