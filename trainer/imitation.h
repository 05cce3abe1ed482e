#pragma once
// Imitation learning of the local policy: cross-entropy against the planner's action toward the short-term goal,
// back-propagated through the GRU over the last `T` steps (the reference updates every 5 steps), Adam 1e-4.
// The reference applies its loss to softmax outputs (a double softmax); this uses the logits. A LibTorch header.
#include <torch/optim/adam.h>

#include "agent/networks/modules.h"
#include "trainer/gradient_sync.h"

namespace ans::trainer {

struct ImitationConfig {
  double lr = 1e-4;
  int update_every = 5;        // steps per update (the sequence length T)
  double max_grad_norm = 0.0;  // 0: no clipping (the reference clips nothing)
  void validate() const;
};

// T steps x N environments.
struct ImitationSequence {
  torch::Tensor rgb;      // [T, N, 3, S, S] float in [0, 1]
  torch::Tensor bins;     // [T, N, 3] int64 (angle, distance, time)
  torch::Tensor masks;    // [T, N] (0 at an episode start)
  torch::Tensor targets;  // [T, N] int64 expert actions
};

struct ImitationResult {
  double loss = 0, accuracy = 0;
  torch::Tensor hidden;  // [N, H] after the last step, detached: the next sequence's h0
};

class ImitationTrainer {
 public:
  ImitationTrainer(networks::LocalPolicyNet net, const ImitationConfig& config);
  ImitationResult update(const ImitationSequence& seq, const torch::Tensor& h0);
  void update_empty();  // data-parallel: no sequences on this rank (SlamTrainer::update_empty)
  void set_sync(GradientSync* sync) { sync_ = sync; }
  torch::optim::Adam& optimizer() { return optimizer_; }

 private:
  networks::LocalPolicyNet net_;
  ImitationConfig cfg_;
  torch::optim::Adam optimizer_;
  GradientSync* sync_ = nullptr;
};

}  // namespace ans::trainer
