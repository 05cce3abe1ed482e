#pragma once
// Classical policies over a batch of environments. A policy object holds one state per environment (independent,
// so act() may run for different envs on different threads) and sees what the agent has: its geocentric map and
// pose estimate in the map frame (the episode start frame, mapping/mapper.h). Actions never allocate after reset().
#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>

#include "agent/mapping/mapper.h"
#include "common/geometry.h"
#include "server/motion/action.h"
#include "server/nav/grid.h"

namespace ans::policies {

struct AgentObservation;  // agent_stack.h

struct PolicyInput {
  const mapping::MapState* map = nullptr;  // obstacle and explored, map frame
  Pose2 T_map_agent;                       // pose estimate
  std::optional<Eigen::Vector2d> goal;     // PointGoal target, map frame
  const AgentObservation* obs = nullptr;   // this step's observation (RGB for learned policies); may be null
};

// Runs body(k) for k in [0, count), possibly in parallel (the agent stack's pool).
using ParallelFor = std::function<void(std::size_t count, const std::function<void(std::size_t)>& body)>;

class Policy {
 public:
  virtual ~Policy() = default;
  virtual std::string_view name() const = 0;
  size_t size() const { return num_envs_; }
  // Starts an episode for env i on a map of this spec; seed feeds the policy's own randomness.
  virtual void reset(size_t env, const nav::GridSpec& map, uint64_t seed) = 0;
  // After each step: the pose estimate before and after the action (planners mark collision cells from it).
  virtual void observe(size_t env, const Pose2& T_map_before, const Pose2& T_map_after, motion::Action action) {}
  virtual motion::Action act(size_t env, const PolicyInput& in) = 0;
  // One round: out[k] = the action of envs[k] given in[k]. Called once per observed round (possibly with no
  // envs, e.g. when every observed episode ended) so batched policies can run one network call for all envs and
  // finish the round's bookkeeping. The default calls act() per env in parallel.
  virtual void act_batch(std::span<const size_t> envs, std::span<const PolicyInput> in, std::span<motion::Action> out,
                         const ParallelFor& parallel) {
    parallel(envs.size(), [&](size_t k) { out[k] = act(envs[k], in[k]); });
  }
  // The current long-term goal (map frame), for pictures; nullopt when there is none.
  virtual std::optional<Eigen::Vector2d> long_term_goal(size_t env) const { return std::nullopt; }

 protected:
  explicit Policy(size_t num_envs) : num_envs_(num_envs) {}
  size_t num_envs_;
};

}  // namespace ans::policies
