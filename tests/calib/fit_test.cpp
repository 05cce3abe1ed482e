// The loop: diagnose -> fit --add the top spec -> compare -> the error falls; the simulator reproduces the effect.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "calib/diagnose.h"
#include "calib/metrics.h"
#include "tests/calib/synthetic.h"

using namespace ans;
using namespace ans::calib;

TEST(Fit, AddingTheTopSpecLowersHeldOutErrorAndTheSimulatorReproducesIt) {
  const std::vector<synth::CovSpec> covs = {{"surface", true, {"carpet", "tile"}}, {"battery", false, {}, 12, 0.5}};
  const auto like = synth::make_like(covs, 30, 100, 11);
  motion::MotionModel truth = motion::MotionModel::builtin("locobot");
  truth.effects.push_back(motion::Effect::from_json(nlohmann::json::parse(
      R"({"effect":"slip","depends_on":"surface","levels":["carpet","tile"],"values":[[-0.06],[0]]})")));
  const auto log = simulate(truth, like, 12);
  const auto held = synth::heldout_split(log);
  DiagnoseOptions opt;
  opt.max_effects = 0;
  const auto d = diagnose(motion::MotionModel::builtin("locobot"), log, held, opt);
  ASSERT_TRUE(d.missing_effect_found);
  // The spec as JSON, as `fit --add` receives it.
  const auto spec = d.to_json()["candidates"][0]["spec"];
  std::vector<bool> train(held.size());
  for (size_t i = 0; i < held.size(); ++i) train[i] = !held[i];
  const auto train_set = make_step_set(log, train), held_set = make_step_set(log, held);
  const auto r = fit_model(motion::MotionModel::builtin("locobot"), {motion::Effect::from_json(spec)}, train_set);
  const auto before = compare_metrics(motion::MotionModel::builtin("locobot").bind(log.schema), held_set);
  const auto after = compare_metrics(r.model.bind(log.schema), held_set);
  EXPECT_LT(after["nll_per_step"]["total"].get<double>(), before["nll_per_step"]["total"].get<double>());
  EXPECT_LT(after["open_loop_drift"][5]["model_translation_rms_m"].get<double>(),
            0.5 * before["open_loop_drift"][5]["model_translation_rms_m"].get<double>());
  const auto& e = r.model.effects.at(0);
  ASSERT_EQ(e.levels[0], "carpet");
  // Within 1.5 half-widths of the 95 % interval (about 3 standard errors); coverage rates: diagnose_test.
  const double half = 0.5 * (e.intervals[1] - e.intervals[0]);
  EXPECT_GT(half, 0.0);
  EXPECT_NEAR(e.values[0], -0.06, 1.5 * half);
  // The simulator's materials are named differently; "carpet" matches "floor_carpet".
  motion::CovariateSchema sim_schema;
  sim_schema.categorical.push_back({"surface", {"floor_tile", "floor_carpet"}});
  const motion::BoundModel b = r.model.bind(sim_schema);
  Rng rng = make_rng(1);
  motion::EpisodeState st;
  double sum[2] = {0, 0};
  for (int32_t code : {0, 1})
    for (int i = 0; i < 2000; ++i) {
      motion::StepContext ctx;
      ctx.action = motion::Action::Forward;
      ctx.categorical_codes = std::span<const int32_t>(&code, 1);
      sum[code] += b.sample_actuation(ctx, st, rng).x / 2000;
    }
  EXPECT_NEAR(sum[1] / sum[0], 0.94, 0.01);
}

TEST(Fit, RefitsSeveralEffectsTogether) {
  const auto like = synth::make_like({{"load", false, {}, 1.0, 0.5}}, 20, 100, 21);
  motion::MotionModel truth = motion::MotionModel::builtin("locobot");
  truth.effects.push_back(motion::Effect::from_json(nlohmann::json::parse(
      R"({"effect":"gain","depends_on":"load","covariate_type":"numeric","center":1,"values":[[-0.03]]})")));
  truth.effects.push_back(motion::Effect::from_json(nlohmann::json::parse(
      R"({"effect":"bias","target":"odometry","actions":["turn_left"],"values":[[0.001,0,0.003]]})")));
  const auto log = simulate(truth, like, 22);
  const auto set = make_step_set(log, std::vector<bool>(log.episodes.size(), true));
  std::vector<motion::Effect> adds;
  for (const auto& e : truth.effects) {
    motion::Effect t = e;
    std::fill(t.values.begin(), t.values.end(), 0.0);
    adds.push_back(t);
  }
  const auto r = fit_model(motion::MotionModel::builtin("locobot"), adds, set);
  ASSERT_EQ(r.model.effects.size(), 2u);
  EXPECT_NEAR(r.model.effects[0].values[0], -0.03, 0.006);
  EXPECT_NEAR(r.model.effects[1].values[2], 0.003, 0.0005);
}
