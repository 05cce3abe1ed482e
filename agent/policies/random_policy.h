#pragma once
// The random baseline: each step one of forward / turn left / turn right, uniformly, from a per-env RNG.
#include <vector>

#include "agent/policies/policy.h"
#include "common/rng.h"

namespace ans::policies {

class RandomPolicy final : public Policy {
 public:
  explicit RandomPolicy(size_t num_envs) : Policy(num_envs), rng_(num_envs) {}
  std::string_view name() const override { return "random"; }
  void reset(size_t env, const nav::GridSpec&, uint64_t seed) override { rng_.at(env) = make_rng(seed, env); }
  motion::Action act(size_t env, const PolicyInput&) override {
    return static_cast<motion::Action>(rng_.at(env)() % motion::kNumMoveActions);
  }

 private:
  std::vector<Rng> rng_;
};

}  // namespace ans::policies
