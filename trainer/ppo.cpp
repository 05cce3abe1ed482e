#include "trainer/ppo.h"

#include <torch/nn/utils/clip_grad.h>

#include "common/error.h"

namespace ans::trainer {

void PpoConfig::validate() const {
  require(lr > 0 && adam_eps > 0, "ppo: lr and adam_eps must be positive");
  require(epochs >= 1 && mini_batches >= 0, "ppo: epochs must be >= 1, mini_batches >= 0");
  require(clip > 0 && value_coef >= 0 && entropy_coef >= 0 && max_grad_norm > 0, "ppo: bad clip or coefficients");
  require(gamma > 0 && gamma <= 1 && gae_lambda >= 0 && gae_lambda <= 1, "ppo: gamma and gae_lambda must be in (0, 1]");
}

RolloutStorage::RolloutStorage(int steps, int envs, int G, const torch::Device& device) : steps_(steps), envs_(envs) {
  require(steps > 0 && envs > 0 && G > 0, "rollout storage: steps, envs and G must be positive");
  const auto f = torch::TensorOptions().dtype(torch::kFloat32).device(device);
  maps = torch::zeros({steps + 1, envs, 8, G, G}, f);
  orientation = torch::zeros({steps + 1, envs}, f.dtype(torch::kInt64));
  actions = torch::zeros({steps, envs, 2}, f);
  log_probs = torch::zeros({steps, envs}, f);
  values = torch::zeros({steps + 1, envs}, f);
  rewards = torch::zeros({steps, envs}, f);
  masks = torch::ones({steps + 1, envs}, f);
  returns = torch::zeros({steps + 1, envs}, f);
}

void RolloutStorage::insert(const torch::Tensor& m, const torch::Tensor& o, const torch::Tensor& a,
                            const torch::Tensor& lp, const torch::Tensor& v, const torch::Tensor& r,
                            const torch::Tensor& mask) {
  require(step_ < steps_, "rollout storage: full (call after_update)");
  maps[step_ + 1].copy_(m);
  orientation[step_ + 1].copy_(o);
  actions[step_].copy_(a);
  log_probs[step_].copy_(lp);
  values[step_].copy_(v);
  rewards[step_].copy_(r);
  masks[step_ + 1].copy_(mask);
  ++step_;
}

void RolloutStorage::after_update() {
  maps[0].copy_(maps[steps_]);
  orientation[0].copy_(orientation[steps_]);
  masks[0].copy_(masks[steps_]);
  step_ = 0;
}

void RolloutStorage::compute_returns(const torch::Tensor& next_value, const PpoConfig& c) {
  torch::NoGradGuard no_grad;
  if (c.use_gae) {
    values[steps_].copy_(next_value);
    auto gae = torch::zeros_like(next_value);
    for (int t = steps_ - 1; t >= 0; --t) {
      const auto delta = rewards[t] + c.gamma * values[t + 1] * masks[t + 1] - values[t];
      gae = delta + c.gamma * c.gae_lambda * masks[t + 1] * gae;
      returns[t].copy_(gae + values[t]);
    }
  } else {
    returns[steps_].copy_(next_value);
    for (int t = steps_ - 1; t >= 0; --t) returns[t].copy_(returns[t + 1] * c.gamma * masks[t + 1] + rewards[t]);
  }
}

PpoLossTerms ppo_loss(const torch::Tensor& log_probs, const torch::Tensor& old_log_probs,
                      const torch::Tensor& adv, const torch::Tensor& values, const torch::Tensor& old_values,
                      const torch::Tensor& returns, const torch::Tensor& entropy, const PpoConfig& c) {
  PpoLossTerms l;
  const auto ratio = (log_probs - old_log_probs).exp();
  const auto surr1 = ratio * adv, surr2 = ratio.clamp(1 - c.clip, 1 + c.clip) * adv;
  l.action_loss = -torch::min(surr1, surr2).mean();
  if (c.clipped_value_loss) {
    const auto clipped = old_values + (values - old_values).clamp(-c.clip, c.clip);
    l.value_loss = 0.5 * torch::max((values - returns).pow(2), (clipped - returns).pow(2)).mean();
  } else {
    l.value_loss = 0.5 * (returns - values).pow(2).mean();
  }
  l.entropy = entropy.mean();
  l.total = c.value_coef * l.value_loss + l.action_loss - c.entropy_coef * l.entropy;
  return l;
}

PpoTrainer::PpoTrainer(networks::GlobalPolicyNet net, const PpoConfig& config)
    : net_(std::move(net)),
      cfg_((config.validate(), config)),
      optimizer_(net_->parameters(), torch::optim::AdamOptions(config.lr).eps(config.adam_eps)) {}

PpoStats PpoTrainer::update(const RolloutStorage& r) {
  const int T = r.steps(), N = r.envs();
  const int64_t B = static_cast<int64_t>(T) * N;
  const int mini = cfg_.mini_batches > 0 ? cfg_.mini_batches : std::max(1, N / 2);
  require(B >= mini, "ppo: fewer samples than mini-batches");
  auto adv = r.returns.slice(0, 0, T) - r.values.slice(0, 0, T);
  adv = ((adv - adv.mean()) / (adv.std() + 1e-5)).reshape({B});
  const auto G = r.maps.size(3);
  const auto maps = r.maps.slice(0, 0, T).reshape({B, 8, G, G});
  const auto orient = r.orientation.slice(0, 0, T).reshape({B});
  const auto actions = r.actions.reshape({B, 2});
  const auto old_lp = r.log_probs.reshape({B});
  const auto old_v = r.values.slice(0, 0, T).reshape({B});
  const auto ret = r.returns.slice(0, 0, T).reshape({B});
  net_->train();
  PpoStats s;
  const int64_t mb = B / mini;
  for (int e = 0; e < cfg_.epochs; ++e) {
    const auto perm = torch::randperm(B, torch::TensorOptions().dtype(torch::kInt64)).to(maps.device());
    for (int k = 0; k < mini; ++k) {
      const auto idx = perm.slice(0, k * mb, (k + 1) * mb);
      const auto out = net_->forward(maps.index_select(0, idx), orient.index_select(0, idx));
      const auto lp = networks::gaussian_log_prob(out, actions.index_select(0, idx));
      const auto l = ppo_loss(lp, old_lp.index_select(0, idx), adv.index_select(0, idx), out.value,
                              old_v.index_select(0, idx), ret.index_select(0, idx), networks::gaussian_entropy(out), cfg_);
      optimizer_.zero_grad();
      l.total.backward();
      // The norm is clipped after the ranks' average, so every rank clips the same gradient.
      if (sync_gradients(sync_, net_->parameters(), static_cast<double>(mb))) {
        torch::nn::utils::clip_grad_norm_(net_->parameters(), cfg_.max_grad_norm);
        optimizer_.step();
      }
      sync_buffers(sync_, net_->buffers(), static_cast<double>(mb));
      s.value_loss += l.value_loss.item<double>();
      s.action_loss += l.action_loss.item<double>();
      s.entropy += l.entropy.item<double>();
      ++s.updates;
    }
  }
  s.value_loss /= s.updates, s.action_loss /= s.updates, s.entropy /= s.updates;
  return s;
}

void PpoTrainer::update_empty() {
  require(cfg_.mini_batches > 0, "ppo: a data-parallel update needs a fixed number of mini-batches");
  for (int e = 0; e < cfg_.epochs; ++e) {
    for (int k = 0; k < cfg_.mini_batches; ++k) {
      optimizer_.zero_grad();
      if (sync_gradients(sync_, net_->parameters(), 0.0)) {
        torch::nn::utils::clip_grad_norm_(net_->parameters(), cfg_.max_grad_norm);
        optimizer_.step();
      }
      sync_buffers(sync_, net_->buffers(), 0.0);
    }
  }
}

}  // namespace ans::trainer
