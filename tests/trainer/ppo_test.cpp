// PPO's returns, advantages and loss on hand-computed rollouts, and an update that learns a one-step bandit.
#include <torch/torch.h>

#include <cmath>

#include "agent/networks/modules.h"
#include "tests/trainer/precision_param.h"
#include "trainer/ppo.h"

namespace ans::trainer {
namespace {

// T = 3, N = 1; the episode ends with action 1 (mask[2] = 0). gamma 0.5, next value 10.
RolloutStorage hand_rollout() {
  RolloutStorage r(3, 1, 4, torch::kCPU);
  const float rewards[3] = {1, 2, 3}, values[3] = {0.5f, 1, 2}, masks[3] = {1, 0, 1};
  for (int t = 0; t < 3; ++t) {
    r.insert(torch::zeros({1, 8, 4, 4}), torch::zeros({1}, torch::kLong), torch::zeros({1, 2}), torch::zeros({1}),
             torch::full({1}, values[t]), torch::full({1}, rewards[t]), torch::full({1}, masks[t]));
  }
  return r;
}

TEST(Ppo, DiscountedReturnsStopAtEpisodeEnds) {
  PpoConfig c;
  c.gamma = 0.5;
  RolloutStorage r = hand_rollout();
  r.compute_returns(torch::full({1}, 10.0f), c);
  // R2 = 3 + 0.5 * 10 = 8; R1 = 2 (the episode ended); R0 = 1 + 0.5 * 2 = 2.
  EXPECT_FLOAT_EQ(r.returns[2][0].item<float>(), 8.0f);
  EXPECT_FLOAT_EQ(r.returns[1][0].item<float>(), 2.0f);
  EXPECT_FLOAT_EQ(r.returns[0][0].item<float>(), 2.0f);
}

TEST(Ppo, GaeMatchesHandComputation) {
  PpoConfig c;
  c.gamma = 0.5;
  c.use_gae = true;
  c.gae_lambda = 0.5;
  RolloutStorage r = hand_rollout();
  r.compute_returns(torch::full({1}, 10.0f), c);
  // d2 = 3 + 5 - 2 = 6 -> R2 = 8; d1 = 2 - 1 = 1 (end), A1 = 1 -> R1 = 2; d0 = 1 + 0.5 - 0.5 = 1,
  // A0 = 1 + 0.25 * 1 = 1.25 -> R0 = 1.75.
  EXPECT_FLOAT_EQ(r.returns[2][0].item<float>(), 8.0f);
  EXPECT_FLOAT_EQ(r.returns[1][0].item<float>(), 2.0f);
  EXPECT_FLOAT_EQ(r.returns[0][0].item<float>(), 1.75f);
}

TEST(Ppo, LossMatchesHandComputation) {
  PpoConfig c;  // clip 0.2, value 0.5, entropy 0.001
  const auto old_lp = torch::tensor({-1.0f, -2.0f});
  const auto lp = old_lp + torch::tensor({std::log(1.5f), std::log(0.5f)});  // ratios 1.5, 0.5
  const auto adv = torch::tensor({1.0f, -1.0f});
  const auto l = ppo_loss(lp, old_lp, adv, torch::tensor({1.0f, 0.0f}), torch::tensor({0.5f, 0.0f}),
                          torch::tensor({2.0f, 1.0f}), torch::tensor({2.0f, 2.0f}), c);
  // Surrogates min(1.5, 1.2) = 1.2 and min(-0.5, -0.8) = -0.8 -> action loss -0.2.
  EXPECT_NEAR(l.action_loss.item<float>(), -0.2f, 1e-6);
  // Clipped value 0.7: max(1, 1.69) and max(1, 1) -> 0.5 * 2.69 / 2.
  EXPECT_NEAR(l.value_loss.item<float>(), 0.6725f, 1e-6);
  EXPECT_NEAR(l.total.item<float>(), 0.5f * 0.6725f - 0.2f - 0.001f * 2.0f, 1e-6);
}

TEST(Ppo, GaussianLogProbAndEntropy) {
  networks::GlobalPolicyOutput out{torch::zeros({1}), torch::zeros({1, 2}), torch::zeros({2})};
  const double lp = networks::gaussian_log_prob(out, torch::tensor({{1.0f, 0.0f}})).item<double>();
  EXPECT_NEAR(lp, -0.5 - std::log(2 * M_PI), 1e-5);
  EXPECT_NEAR(networks::gaussian_entropy(out)[0].item<double>(), 1.0 + std::log(2 * M_PI), 1e-5);
}

// One-step episodes with reward = the action's first coordinate: PPO must move the mean up.
TEST_P(BothPrecisions, PpoUpdateImprovesABandit) {
  torch::manual_seed(11);
  const auto arch = networks::Arch::tiny();
  networks::GlobalPolicyNet net(arch);
  PpoConfig c;
  c.lr = 3e-3;
  PpoTrainer trainer(net, c);
  const int T = 4, N = 8, G = arch.global.G;
  RolloutStorage r(T, N, G, torch::kCPU);
  const auto maps = torch::rand({N, 8, G, G});
  const auto orient = torch::randint(0, 72, {N}, torch::kLong);
  r.maps[0].copy_(maps);
  auto mean_x = [&] {
    torch::NoGradGuard g;
    return net->forward(maps, orient).mean.select(1, 0).mean().item<double>();
  };
  const double before = mean_x();
  for (int iter = 0; iter < 15; ++iter) {
    for (int t = 0; t < T; ++t) {
      torch::NoGradGuard g;
      const auto out = net->forward(maps, orient);
      const auto a = networks::gaussian_sample(out, false);
      r.insert(maps, orient, a, networks::gaussian_log_prob(out, a), out.value, a.select(1, 0), torch::zeros({N}));
    }
    r.compute_returns(torch::zeros({N}), c);
    const PpoStats s = trainer.update(r);
    EXPECT_EQ(s.updates, c.epochs * N / 2);
    EXPECT_TRUE(std::isfinite(s.value_loss));
    r.after_update();
  }
  EXPECT_GT(mean_x(), before + 0.3);
}

}  // namespace
}  // namespace ans::trainer
