#pragma once
// Test helpers: hand-made learned samples of the tiny arch's sizes (64 x 64 frames, V = 32, G = 32).
#include <cstdint>
#include <vector>

#include "agent/learned/samples.h"

namespace ans::test {

inline learned::StepSample step_sample(std::uint32_t env, std::uint64_t episode, int step, int S = 64, int V = 32) {
  learned::StepSample s;
  s.env = env;
  s.episode = episode;
  s.step = step;
  s.rgb.assign(static_cast<std::size_t>(S) * S * 3, static_cast<std::uint8_t>(step * 7 + env));
  s.odometry = {0.25, 0.0, 0.01 * step};
  s.has_supervision = true;
  s.proj_bits.assign(static_cast<std::size_t>(2) * V * V / 8, static_cast<std::uint8_t>(0x0f));
  s.true_change = {0.24, 0.01, 0.0};
  s.local_bins = {3, 4, 0};
  s.expert_action = step % 3;
  return s;
}

inline learned::GlobalSample global_sample(std::uint32_t env, std::uint64_t episode, int decision, bool done = false,
                                           std::uint64_t version = 0, int G = 32) {
  learned::GlobalSample g;
  g.env = env;
  g.episode = episode;
  g.decision = decision;
  g.G = G;
  g.maps.assign(static_cast<std::size_t>(8) * G * G, static_cast<std::uint8_t>(decision));
  g.orientation_bin = decision % 72;
  g.action = {0.1f * decision, -0.1f};
  g.log_prob = -1.0f;
  g.value = 0.5f;
  g.reward = 0.02f * decision;
  g.done = done;
  g.weights_version = version;
  return g;
}

}  // namespace ans::test
