#pragma once
// Data-parallel updates (trainer/distributed/): between backward() and the optimiser step, each rank's gradients
// are replaced by their average over the ranks, weighted by the samples each rank's share of the update had. A
// rank with no samples for an update still takes part (weight 0), so every rank runs the same optimiser steps on
// the same gradients and their weights stay equal bit for bit. A LibTorch header.
#include <torch/types.h>

#include <vector>

namespace ans::trainer {

class GradientSync {
 public:
  virtual ~GradientSync() = default;
  // grad := sum_r(w_r g_r) / sum_r(w_r); a gradient undefined on every rank stays undefined (Adam skips it), one
  // undefined on some ranks counts as zeros there. Returns false when every weight was 0 (then skip the step).
  virtual bool average(const std::vector<torch::Tensor>& params, double weight) = 0;
  // After the step: buffers that the forward pass changed (batch-norm running statistics) := their weighted
  // average, so the ranks' networks stay equal in eval mode too. Integer buffers are rounded.
  virtual void average_buffers(const std::vector<torch::Tensor>& buffers, double weight) = 0;
};

// The trainers' call: true without a sync (one process), else the ranks' average.
inline bool sync_gradients(GradientSync* sync, const std::vector<torch::Tensor>& params, double weight) {
  return sync == nullptr || sync->average(params, weight);
}
inline void sync_buffers(GradientSync* sync, const std::vector<torch::Tensor>& buffers, double weight) {
  if (sync != nullptr && !buffers.empty()) sync->average_buffers(buffers, weight);
}

}  // namespace ans::trainer
