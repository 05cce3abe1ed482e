#pragma once
// PPO for the global policy, as the reference (pytorch-a2c-ppo-acktr): rollout storage, returns (discounted or GAE),
// clipped surrogate + clipped value loss - entropy bonus, Adam, gradient-norm clipping. A LibTorch header.
#include <torch/optim/adam.h>

#include "agent/networks/modules.h"
#include "trainer/gradient_sync.h"

namespace ans::trainer {

struct PpoConfig {
  double lr = 2.5e-5, adam_eps = 1e-5;
  int epochs = 4;
  int mini_batches = 0;  // 0: envs / 2 (at least 1), the reference's "auto"
  double clip = 0.2;
  double value_coef = 0.5, entropy_coef = 0.001;
  double max_grad_norm = 0.5;
  double gamma = 0.99;
  bool use_gae = false;
  double gae_lambda = 0.95;
  bool clipped_value_loss = true;
  void validate() const;
};

// T global steps x N environments. Index t of maps/orientation/values/masks is the state before action t; the
// mask at t + 1 is 0 when the episode ended with action t.
class RolloutStorage {
 public:
  RolloutStorage(int steps, int envs, int G, const torch::Device& device);
  // The state after the current step's action, and what the action produced.
  void insert(const torch::Tensor& maps, const torch::Tensor& orientation, const torch::Tensor& action,
              const torch::Tensor& log_prob, const torch::Tensor& value, const torch::Tensor& reward,
              const torch::Tensor& mask);
  void after_update();  // the last state starts the next rollout
  void compute_returns(const torch::Tensor& next_value, const PpoConfig& config);
  int steps() const { return steps_; }
  int envs() const { return envs_; }
  int step() const { return step_; }

  torch::Tensor maps;         // [T+1, N, 8, G, G]
  torch::Tensor orientation;  // [T+1, N] int64
  torch::Tensor actions;      // [T, N, 2]
  torch::Tensor log_probs;    // [T, N]
  torch::Tensor values;       // [T+1, N]
  torch::Tensor rewards;      // [T, N]
  torch::Tensor masks;        // [T+1, N]
  torch::Tensor returns;      // [T+1, N]

 private:
  int steps_, envs_, step_ = 0;
};

struct PpoLossTerms {
  torch::Tensor action_loss, value_loss, entropy, total;
};
// All inputs [B]; advantages already normalised.
PpoLossTerms ppo_loss(const torch::Tensor& log_probs, const torch::Tensor& old_log_probs,
                      const torch::Tensor& advantages, const torch::Tensor& values, const torch::Tensor& old_values,
                      const torch::Tensor& returns, const torch::Tensor& entropy, const PpoConfig& config);

struct PpoStats {
  double value_loss = 0, action_loss = 0, entropy = 0;
  int updates = 0;
};

class PpoTrainer {
 public:
  PpoTrainer(networks::GlobalPolicyNet net, const PpoConfig& config);
  // Needs compute_returns first. Minibatches come from torch's global generator (saved in checkpoints).
  PpoStats update(const RolloutStorage& rollout);
  // Data-parallel: no columns on this rank; takes part in each of the epochs x mini-batches averages with weight 0
  // (needs mini_batches > 0, so every rank runs as many steps).
  void update_empty();
  void set_sync(GradientSync* sync) { sync_ = sync; }
  torch::optim::Adam& optimizer() { return optimizer_; }
  const PpoConfig& config() const { return cfg_; }

 private:
  networks::GlobalPolicyNet net_;
  PpoConfig cfg_;
  torch::optim::Adam optimizer_;
  GradientSync* sync_ = nullptr;
};

}  // namespace ans::trainer
