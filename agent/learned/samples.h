#pragma once
// What a learning worker sends the trainer (plain C++, no LibTorch, no DDS): the contract between the learned agent
// stack (agent/learned/) that produces samples and the trainer link (agent/worker/trainer_link.h) that puts them on
// the wire (idl/rollout.idl). Compact by construction: uint8 frames, bit-packed ground truth, uint8 map summaries.
//
// Episodes are named by (worker, env, episode): `episode` counts the episodes a worker started (unique per worker),
// so the trainer pairs consecutive frames of one episode (SLAM samples need the previous frame) and strings the
// global decisions of one episode into a PPO rollout.
#include <array>
#include <cstdint>
#include <vector>

#include "common/geometry.h"

namespace ans::learned {

// One environment step: the SLAM training sample (with the previous StepSample of the same episode) and the local
// policy's imitation sample.
struct StepSample {
  std::uint32_t env = 0;        // worker-local environment slot
  std::uint64_t episode = 0;    // worker-unique episode counter
  std::int32_t step = 0;        // step within the episode; 0 = the first frame after a reset
  std::vector<std::uint8_t> rgb;  // the current frame, S x S x 3 uint8, HWC, top row first
  Pose2 odometry;               // noisy pose change previous -> current frame (meaningless at step 0)
  bool has_supervision = false; // the two fields below are valid
  std::vector<std::uint8_t> proj_bits;  // 2 x V x V ground-truth egocentric projection, channel 0 obstacle, 1 explored,
                                        // bit i = cell i, LSB first (the idl/step.idl proj_bits layout)
  Pose2 true_change;            // true pose change previous -> current frame, same frame as odometry
  // Local policy: the binned inputs it saw at this step (angle, distance, time) and the planner's expert action
  // (motion::Action order: 0 forward, 1 left, 2 right); -1 = no imitation target (e.g. the episode's last frame).
  std::array<std::int32_t, 3> local_bins{0, 0, 0};
  std::int32_t expert_action = -1;
  std::uint64_t weights_version = 0;  // version of the networks that acted (0 = initial / from file)
};

// One decision of the global policy, sent once its outcome is known (at the next decision or the episode's end).
struct GlobalSample {
  std::uint32_t env = 0;
  std::uint64_t episode = 0;
  std::int32_t decision = 0;    // 0, 1, 2, ... within the episode (one every 25 steps)
  std::int32_t G = 0;           // map summary side
  std::vector<std::uint8_t> maps;  // 8 x G x G state at the decision, probabilities quantised to uint8 (x 255)
  std::int32_t orientation_bin = 0;  // 5 deg bins
  std::array<float, 2> action{0.0f, 0.0f};  // pre-sigmoid Gaussian sample
  float log_prob = 0.0f, value = 0.0f;
  float reward = 0.0f;          // 0.02 x m2 newly covered (ground truth) until the next decision or the end
  bool done = false;            // the episode ended before the next decision
  std::uint64_t weights_version = 0;
};

// One finished episode, for the trainer's metrics (coverage per episode, map and pose quality as the worker saw them).
struct EpisodeSummary {
  std::uint32_t env = 0;
  std::uint64_t episode = 0;
  std::int32_t steps = 0;
  double covered_m2 = 0.0, coverage_ratio = 0.0;  // ground truth at the end
  double pose_error_m = 0.0;       // |estimated - true| position at the end (the learned pose estimate)
  double odometry_error_m = 0.0;   // |dead-reckoned odometry - true| position at the end, for comparison
  double network_ms = 0.0, step_ms = 0.0;  // worker time in network math / in whole steps over the episode
  std::uint64_t weights_version = 0;
};

}  // namespace ans::learned
