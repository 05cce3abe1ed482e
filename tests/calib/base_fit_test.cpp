// Refitting the base mixtures: EM on a known mixture, and a model rebuilt from logs explains held-out steps as
// well as the model that made them.
#include <gtest/gtest.h>

#include "calib/base_fit.h"
#include "tests/calib/synthetic.h"

using namespace ans;
using namespace ans::calib;

TEST(FitGmm, RecoversTwoSeparatedComponents) {
  Rng rng = make_rng(11, 0);
  std::normal_distribution<double> n01;
  std::vector<motion::Vec3> pts;
  for (int i = 0; i < 3000; ++i) {
    const bool second = i % 4 == 0;  // weight 0.25
    pts.push_back({(second ? 0.23 : 0.25) + 0.003 * n01(rng), 0.002 * n01(rng), (second ? 0.02 : 0.0) + 0.004 * n01(rng)});
  }
  const motion::Gmm3 g = fit_gmm(pts, 2, 1);
  ASSERT_EQ(g.components.size(), 2u);
  const auto& small = g.components[0].weight < g.components[1].weight ? g.components[0] : g.components[1];
  EXPECT_NEAR(small.weight, 0.25, 0.03);
  EXPECT_NEAR(small.mean[0], 0.23, 0.001);
  EXPECT_NEAR(small.mean[2], 0.02, 0.002);
  EXPECT_NEAR(std::sqrt(small.cov[0]), 0.003, 0.0005);
}

TEST(RefitBase, ARebuiltModelExplainsHeldOutStepsLikeTheTruth) {
  const auto like = synth::make_like({}, 80, 100, 21);
  const motion::MotionModel truth = motion::MotionModel::builtin("locobot");
  const auto log = simulate(truth, like, 22);
  const auto held = synth::heldout_split(log);
  std::vector<bool> train(held.size());
  for (size_t i = 0; i < held.size(); ++i) train[i] = !held[i];
  const auto tr = make_step_set(log, train), te = make_step_set(log, held);
  // Start from a robot nobody measured: the ideal model.
  const auto r = refit_base(motion::MotionModel::builtin("ideal"), tr);
  ASSERT_EQ(r.choices.size(), 6u);
  for (const auto& c : r.choices) EXPECT_EQ(c.heldout_ll_per_step.size(), static_cast<size_t>(std::min(4, static_cast<int>(c.steps) / 60)));
  const auto nll = [&](const motion::MotionModel& m) {
    const auto ll = step_log_likelihoods(m.bind(log.schema), te);
    double s = 0;
    for (double v : ll) s -= v;
    return s / static_cast<double>(ll.size());
  };
  const double n_truth = nll(truth), n_refit = nll(r.model), n_ideal = nll(motion::MotionModel::builtin("ideal"));
  EXPECT_LT(n_refit, n_truth + 0.05) << "truth " << n_truth << " refit " << n_refit;
  EXPECT_LT(n_refit, n_ideal - 1.0) << "ideal " << n_ideal;
  // The forward actuation mean is the LoCoBot's 0.2457 m.
  EXPECT_NEAR(r.model.actions[0].actuation.mean()[0], truth.actions[0].actuation.mean()[0], 0.001);
}
