#include "trainer/imitation.h"

#include <torch/nn/functional/loss.h>
#include <torch/nn/utils/clip_grad.h>

#include "common/error.h"

namespace ans::trainer {

void ImitationConfig::validate() const {
  require(lr > 0 && update_every >= 1 && max_grad_norm >= 0, "imitation: lr > 0, update_every >= 1, max_grad_norm >= 0");
}

ImitationTrainer::ImitationTrainer(networks::LocalPolicyNet net, const ImitationConfig& config)
    : net_(std::move(net)), cfg_((config.validate(), config)), optimizer_(net_->parameters(), torch::optim::AdamOptions(config.lr)) {}

ImitationResult ImitationTrainer::update(const ImitationSequence& s, const torch::Tensor& h0) {
  require(s.rgb.dim() == 5 && s.bins.dim() == 3 && s.masks.dim() == 2 && s.targets.dim() == 2,
          "imitation: sequence tensors must be [T, N, ...]");
  const int64_t T = s.rgb.size(0);
  net_->train();
  torch::Tensor h = h0, loss = torch::zeros({}, s.rgb.options()), correct = torch::zeros({}, s.rgb.options());
  for (int64_t t = 0; t < T; ++t) {
    const auto out = net_->forward(s.rgb[t], s.bins[t], h, s.masks[t]);
    loss = loss + torch::nn::functional::cross_entropy(out.logits, s.targets[t]);
    correct = correct + (out.logits.argmax(1) == s.targets[t]).to(torch::kFloat32).mean().detach();
    h = out.hidden;
  }
  loss = loss / static_cast<double>(T);
  optimizer_.zero_grad();
  loss.backward();
  // Weighted by sequences: the loss is a mean over them.
  const double w = static_cast<double>(s.rgb.size(1));
  if (sync_gradients(sync_, net_->parameters(), w)) {
    if (cfg_.max_grad_norm > 0) torch::nn::utils::clip_grad_norm_(net_->parameters(), cfg_.max_grad_norm);
    optimizer_.step();
  }
  sync_buffers(sync_, net_->buffers(), w);
  return {loss.item<double>(), correct.item<double>() / static_cast<double>(T), h.detach()};
}

void ImitationTrainer::update_empty() {
  optimizer_.zero_grad();
  if (sync_gradients(sync_, net_->parameters(), 0.0)) {
    if (cfg_.max_grad_norm > 0) torch::nn::utils::clip_grad_norm_(net_->parameters(), cfg_.max_grad_norm);
    optimizer_.step();
  }
  sync_buffers(sync_, net_->buffers(), 0.0);
}

}  // namespace ans::trainer
