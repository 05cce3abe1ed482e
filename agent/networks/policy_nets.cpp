// Global policy (actor-critic over the map) and local policy (RGB + goal embeddings + GRU).
#include <torch/nn.h>

#include <cmath>

#include "agent/networks/modules.h"
#include "agent/networks/precision.h"
#include "common/error.h"

namespace ans::networks {
namespace nn = torch::nn;

GlobalPolicyNetImpl::GlobalPolicyNetImpl(const Arch& arch) : G_(arch.global.G) {
  arch.validate();
  const auto& g = arch.global;
  const auto& c = g.channels;
  auto conv = [](int in, int out) { return nn::Conv2d(nn::Conv2dOptions(in, out, 3).padding(1)); };
  auto pool = [] { return nn::MaxPool2d(nn::MaxPool2dOptions(2)); };
  conv_ = register_module("conv", nn::Sequential(pool(), conv(8, c[0]), nn::ReLU(), pool(), conv(c[0], c[1]), nn::ReLU(),
                                                 pool(), conv(c[1], c[2]), nn::ReLU(), pool(), conv(c[2], c[3]),
                                                 nn::ReLU(), conv(c[3], c[4]), nn::ReLU()));
  {
    torch::NoGradGuard no_grad;
    flat_ = static_cast<int>(conv_->forward(torch::zeros({1, 8, G_, G_})).numel());
  }
  orientation_ = register_module("orientation", nn::Embedding(g.orientation_bins, g.orientation_dim));
  fc1_ = register_module("fc1", nn::Linear(flat_ + g.orientation_dim, g.hidden));
  fc2_ = register_module("fc2", nn::Linear(g.hidden, g.hidden2));
  critic_ = register_module("critic", nn::Linear(g.hidden2, 1));
  actor_mean_ = register_module("actor_mean", nn::Linear(g.hidden2, 2));
  log_std_ = register_parameter("actor_log_std", torch::zeros({2}));
}

GlobalPolicyOutput GlobalPolicyNetImpl::forward(const torch::Tensor& maps, const torch::Tensor& orientation_bin) {
  require(maps.dim() == 4 && maps.size(1) == 8 && maps.size(2) == G_ && maps.size(3) == G_,
          "global policy: maps must be [N, 8, G, G] with G = " + std::to_string(G_));
  require(orientation_bin.dim() == 1 && orientation_bin.size(0) == maps.size(0),
          "global policy: orientation bins must be [N]");
  torch::Tensor x;
  {
    MixedPrecisionScope mixed(maps.is_cuda());
    x = conv_->forward(conv_input(maps)).flatten(1).to(torch::kFloat32);
  }
  x = torch::cat({x, orientation_(orientation_bin)}, 1);
  x = torch::relu(fc2_(torch::relu(fc1_(x))));
  return {critic_(x).squeeze(1), actor_mean_(x), log_std_};
}

torch::Tensor gaussian_log_prob(const GlobalPolicyOutput& out, const torch::Tensor& action) {
  const auto var = (2 * out.log_std).exp();
  const auto lp = -(action - out.mean).pow(2) / (2 * var) - out.log_std - 0.5 * std::log(2 * M_PI);
  return lp.sum(1);
}

torch::Tensor gaussian_entropy(const GlobalPolicyOutput& out) {
  const auto e = (0.5 + 0.5 * std::log(2 * M_PI) + out.log_std).sum();
  return e.expand({out.mean.size(0)});
}

torch::Tensor gaussian_sample(const GlobalPolicyOutput& out, bool deterministic) {
  if (deterministic) return out.mean;
  return out.mean + out.log_std.exp() * torch::randn_like(out.mean);
}

LocalPolicyNetImpl::LocalPolicyNetImpl(const Arch& arch)
    : hidden_(arch.local.hidden), time_bins_(arch.local.time_bins) {
  arch.validate();
  const auto& l = arch.local;
  trunk_ = register_module("trunk", ResNetTrunk(l.trunk));
  reduce_ = register_module("reduce", nn::Conv2d(nn::Conv2dOptions(l.trunk.out_channels(), l.reduce_channels, 1)));
  {
    torch::NoGradGuard no_grad;
    const int S = arch.frame_size;
    flat_ = static_cast<int>(reduce_(trunk_(torch::zeros({1, 3, S, S}))).numel());
  }
  proj_ = register_module("proj", nn::Linear(flat_, l.hidden - l.embeddings_dim()));
  dropout_ = register_module("dropout", nn::Dropout(l.dropout));
  angle_ = register_module("angle", nn::Embedding(l.angle_bins, l.embedding_dim));
  distance_ = register_module("distance", nn::Embedding(l.distance_bins, l.embedding_dim));
  if (time_bins_ > 0) time_ = register_module("time", nn::Embedding(l.time_bins, l.time_dim));
  fc_ = register_module("fc", nn::Linear(l.hidden, l.hidden));
  gru_ = register_module("gru", nn::GRUCell(l.hidden, l.hidden));
  policy_ = register_module("policy", nn::Linear(l.hidden, l.actions));
}

LocalPolicyOutput LocalPolicyNetImpl::forward(const torch::Tensor& rgb, const torch::Tensor& bins,
                                              const torch::Tensor& hidden, const torch::Tensor& masks) {
  const int64_t N = rgb.size(0);
  require(bins.dim() == 2 && bins.size(0) == N && bins.size(1) == 3, "local policy: bins must be [N, 3]");
  require(hidden.dim() == 2 && hidden.size(0) == N && hidden.size(1) == hidden_, "local policy: hidden must be [N, H]");
  require(masks.dim() == 1 && masks.size(0) == N, "local policy: masks must be [N]");
  torch::Tensor x;
  {
    MixedPrecisionScope mixed(rgb.is_cuda());
    x = torch::relu(proj_(torch::relu(reduce_(trunk_(conv_input(rgb)))).flatten(1))).to(torch::kFloat32);
  }
  // Embeddings, the GRU (a recurrence: rounding would accumulate) and the policy head in float32.
  x = dropout_(x);
  std::vector<torch::Tensor> parts{x, angle_(bins.select(1, 0)), distance_(bins.select(1, 1))};
  if (time_bins_ > 0) parts.push_back(time_(bins.select(1, 2)));
  x = torch::relu(fc_(torch::cat(parts, 1)));
  LocalPolicyOutput out;
  out.hidden = gru_(x, hidden * masks.unsqueeze(1));
  out.logits = policy_(out.hidden);
  return out;
}

}  // namespace ans::networks
