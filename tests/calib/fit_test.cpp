// The loop: diagnose -> fit --add the top spec -> compare -> the error falls; the simulator reproduces the effect.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "calib/base_fit.h"
#include "calib/diagnose.h"
#include "calib/metrics.h"
#include "common/error.h"
#include "tests/calib/mechanism.h"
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

namespace {

// A mechanism-level log (tests/calib/mechanism.h) and a base refitted from a null log of the same robot.
struct MechanismCase {
  MeasurementLog log;
  motion::MotionModel base;
  std::vector<bool> held;
};

MechanismCase mechanism_case(std::vector<mech::Mechanism> hidden, uint64_t seed) {
  MechanismCase c;
  mech::Scenario null_run;
  null_run.seed = 7000 + seed;
  const auto null_log = mech::generate(mech::Robot{}, null_run);
  c.base = refit_base(motion::MotionModel::builtin("ideal"),
                      make_step_set(null_log, std::vector<bool>(null_log.episodes.size(), true)))
               .model;
  mech::Scenario s;
  s.hidden = std::move(hidden);
  s.episodes = 90;
  s.seed = seed;
  c.log = mech::generate(mech::Robot{}, s);
  c.held.assign(c.log.episodes.size(), false);
  for (size_t e = 60; e < c.held.size(); ++e) c.held[e] = true;
  return c;
}

double heldout_nll(const motion::MotionModel& m, const MechanismCase& c) {
  const auto set = make_step_set(c.log, c.held);
  const auto ll = step_log_likelihoods(m.bind(c.log.schema), set);
  double s = 0;
  for (double v : ll) s -= v;
  return s / static_cast<double>(ll.size());
}

}  // namespace

TEST(Fit, AUserExpressionEffectLowersHeldOutNllAndRecoversThePhysics) {
  // An off-centre payload pulls the robot sideways while it drives (mechanism payload_pull: -0.8 deg of yaw per kg
  // per metre, so -0.2 deg per kg on a 0.25 m step). The user writes that mechanism as an expression by hand.
  const auto c = mechanism_case({mech::Mechanism::PayloadPull}, 31);
  const auto spec = nlohmann::json::parse(
      R"({"effect":"term","channel":"unseen","form":"offset","component":"theta","actions":["forward"],
          "expr":"pull * payload_kg * 0.25","parameters":["pull"]})");
  std::vector<bool> train(c.held.size());
  for (size_t i = 0; i < train.size(); ++i) train[i] = !c.held[i];
  const auto r = fit_model(c.base, {motion::Effect::from_json(spec)}, make_step_set(c.log, train));
  EXPECT_LT(heldout_nll(r.model, c), heldout_nll(c.base, c) - 0.05);
  const auto& e = r.model.effects.back();
  ASSERT_EQ(e.parameters, std::vector<std::string>{"pull"});
  EXPECT_NEAR(e.values[0], deg2rad(-0.8), deg2rad(0.08)) << "rad per kg per metre";
  EXPECT_LE(e.intervals[0], e.values[0]);
  EXPECT_GE(e.intervals[1], e.values[0]);
  // The model file keeps the expression and reloads.
  const auto j = r.model.to_json();
  const auto back = motion::MotionModel::from_json(j, "round trip");
  EXPECT_EQ(back.effects.back().expr, "pull * payload_kg * 0.25");
}

TEST(Fit, ABadExpressionIsOneClearError) {
  const auto bad = [](const char* expr, const char* params) {
    try {
      motion::Effect::from_json(nlohmann::json::parse(std::string(R"({"effect":"term","channel":"seen","form":"offset","component":"x","expr":")") +
                                                      expr + R"(","parameters":)" + params + "}"));
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(bad("a * (payload_kg", R"(["a"])").find("effect expression 'a * (payload_kg'"), std::string::npos);
  EXPECT_NE(bad("a * payload_kg", R"(["b"])").find("parameter 'b' does not appear"), std::string::npos);
  // A name the logs lack is caught when the model meets the logs.
  motion::MotionModel m = motion::MotionModel::builtin("locobot");
  m.effects.push_back(motion::Effect::from_json(nlohmann::json::parse(
      R"({"effect":"term","channel":"seen","form":"offset","component":"x","expr":"a * payload_lb","parameters":["a"]})")));
  motion::CovariateSchema schema;
  schema.numeric = {"payload_kg"};
  try {
    m.bind(schema);
    ADD_FAILURE() << "bound an expression over a missing column";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("'payload_lb' is not a parameter, a numeric covariate of the logs or a built-in"),
              std::string::npos)
        << e.what();
  }
}

TEST(Fit, TheFittedModelReproducesTheMechanismsSignatureInSimulation) {
  // Close the loop on a cause the tool was not built from: surface slip on carpet. diagnose, fit the chosen effect,
  // simulate the log's actions with the fitted model, compare conditional means per floor with the measurement.
  const auto c = mechanism_case({mech::Mechanism::SurfaceSlip}, 32);
  DiagnoseOptions opt;
  opt.max_effects = 1;
  const auto d = diagnose(c.base, c.log, c.held, opt);
  ASSERT_TRUE(d.missing_effect_found) << d.conclusion;
  const auto sim = simulate(d.fitted, c.log, 33);
  const auto mean_forward = [](const MeasurementLog& log, const std::string& floor, bool odometry) {
    const auto set = make_step_set(log, std::vector<bool>(log.episodes.size(), true));
    const int fi = log.schema.categorical_index("floor");
    double s = 0;
    int n = 0;
    for (size_t i = 0; i < set.size(); ++i) {
      if (set.steps[i].action != motion::Action::Forward) continue;
      const int32_t code = set.contexts[i].categorical_codes[static_cast<size_t>(fi)];
      if (log.schema.categorical[static_cast<size_t>(fi)].levels[static_cast<size_t>(code)] != floor) continue;
      s += odometry ? set.steps[i].o.x : set.steps[i].u.x;
      ++n;
    }
    return s / n;
  };
  for (const char* floor : {"carpet", "tile", "wood"})
    for (bool odometry : {false, true})
      EXPECT_NEAR(mean_forward(sim, floor, odometry), mean_forward(c.log, floor, odometry), 0.003)
          << floor << (odometry ? " odometry" : " truth");
  // The slip itself: carpet 3 % short in truth, not in odometry, in the simulation as measured.
  EXPECT_NEAR(mean_forward(sim, "carpet", false) / mean_forward(sim, "tile", false), 0.97, 0.006);
  EXPECT_NEAR(mean_forward(sim, "carpet", true) / mean_forward(sim, "tile", true), 1.0, 0.006);
}
