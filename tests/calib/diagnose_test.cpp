// Hidden effects: logs simulated from a model carrying one effect, diagnosed against the model without it.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "calib/diagnose.h"
#include "tests/calib/synthetic.h"

using namespace ans;
using namespace ans::calib;

namespace {

struct Names {
  std::string cat, num;
};

// Covariate names, decoys and levels vary with the seed so nothing depends on particular names.
std::vector<synth::CovSpec> covariates(uint64_t seed, Names& n) {
  const char* cats[] = {"floor_material", "surface", "terrain"};
  const char* nums[] = {"battery_v", "supply_voltage", "payload_kg"};
  n.cat = cats[seed % 3];
  n.num = nums[(seed / 3) % 3];
  return {
      {n.cat, true, {"carpet", "tile", "wood"}},
      {n.num, false, {}, 12.0, 0.6},
      {"decoy_corr", false, {}, 3.0, 1.0, n.num},  // correlated 0.6 with the true covariate
      {"humidity", false, {}, 50.0, 10.0},
      {"zone", true, {"a", "b", "c", "d"}},
      {"lights", true, {"on", "off"}},
  };
}

std::string kind_name(const motion::Effect& e) { return e.named_as(); }

struct Outcome {
  int first_right = 0, runs = 0, covered = 0, held_gain = 0;
};

// What the top candidate claims: "<channel>|mean|<dep>" or "<channel>|noise|<dep>" for grammar terms,
// "<kind>|<dep>" for the named effects the grammar lacks (see diagnose.cpp claim_key).
std::string claim(const motion::Effect& e, const std::string& dep) {
  if (e.kind != motion::EffectKind::Term) return std::string(motion::effect_name(e.kind)) + "|" + dep;
  return std::string(motion::channel_name(e.channel)) + "|" + (e.form == motion::Form::Noise ? "noise" : "mean") + "|" + dep;
}

// spec_fn builds the hidden effect for the names of this seed; kind: the accepted claims without the dependence,
// separated by ','; the dependence is the categorical (true), numeric (false) or fixed_dep (a '/' list).
template <typename SpecFn>
Outcome run(SpecFn spec_fn, const std::string& kind, bool expect_dep_cat_or_num_or_fixed, int seeds, int episodes,
            bool collided = false, const char* fixed_dep = nullptr, int coverage_param = 0) {
  Outcome o;
  for (int s = 0; s < seeds; ++s) {
    Names n;
    const auto covs = covariates(static_cast<uint64_t>(s), n);
    const auto like = synth::make_like(covs, episodes, 100, 100 + static_cast<uint64_t>(s), collided);
    motion::MotionModel truth = motion::MotionModel::builtin("locobot");
    const motion::Effect hidden = motion::Effect::from_json(spec_fn(n));
    truth.effects.push_back(hidden);
    const auto log = simulate(truth, like, 1000 + static_cast<uint64_t>(s));
    DiagnoseOptions opt;
    opt.max_effects = 0;
    const auto d = diagnose(motion::MotionModel::builtin("locobot"), log, synth::heldout_split(log), opt);
    ++o.runs;
    const auto& top = d.candidates.at(0);
    const auto j = top.fit.effect.to_json();
    const std::string dep = j["depends_on"].is_null() ? "none" : j["depends_on"].get<std::string>();
    const std::string want_deps = fixed_dep ? fixed_dep : expect_dep_cat_or_num_or_fixed ? n.cat : n.num;
    bool right = false;
    for (size_t a = 0; a <= kind.size();) {
      const size_t b = std::min(kind.find(',', a), kind.size());
      for (size_t p = 0; p <= want_deps.size();) {
        const size_t q = std::min(want_deps.find('/', p), want_deps.size());
        right |= claim(top.fit.effect, dep) == kind.substr(a, b - a) + "|" + want_deps.substr(p, q - p);
        p = q + 1;
      }
      a = b + 1;
    }
    right &= d.missing_effect_found;
    o.first_right += right;
    if (!right) ADD_FAILURE() << "seed " << s << ": top " << top.fit.effect.label() << " dBIC " << top.delta_bic << "; " << d.conclusion;
    o.held_gain += top.heldout_delta_nll_per_step < 0 && d.ladder.size() == 1;
    // The fitted interval covers the truth (first block with a non-zero true value, parameter coverage_param).
    if (right && top.fit.effect.values.size() == hidden.values.size() && top.fit.effect.named_as() == kind_name(hidden)) {
      const int P = hidden.params_per_block();
      for (size_t b = 0; b < hidden.values.size() / static_cast<size_t>(P); ++b) {
        const size_t k = b * static_cast<size_t>(P) + static_cast<size_t>(coverage_param);
        if (hidden.values[k] == 0.0) continue;
        o.covered += top.fit.effect.intervals[2 * k] <= hidden.values[k] && hidden.values[k] <= top.fit.effect.intervals[2 * k + 1];
        break;
      }
    }
  }
  return o;
}

void expect_rates(const Outcome& o, bool check_coverage = true) {
  EXPECT_GE(o.first_right, (o.runs * 95 + 99) / 100) << "right kind and covariate first in " << o.first_right << "/" << o.runs;
  EXPECT_EQ(o.held_gain, o.runs);
  if (check_coverage) {
    EXPECT_GE(o.covered, o.runs - 2) << "interval covers the truth in " << o.covered << "/" << o.runs;
  }
}

nlohmann::json J(const std::string& s) { return nlohmann::json::parse(s); }

}  // namespace

// Half the per-step sigma (forward x sd ~3.5 mm; 0.0072 x 0.245 m = 1.75 mm) at 6,000 steps.
TEST(Diagnose, FindsHalfSigmaSlipOnAFloorLevelAt6000Steps) {
  const auto o = run([](const Names& n) {
    return J(R"({"effect":"slip","actions":["forward"],"depends_on":")" + n.cat + R"(","levels":["carpet","tile","wood"],"values":[[-0.0072],[0],[0]]})");
  }, "unseen|mean", true, 10, 60);
  expect_rates(o);
}

TEST(Diagnose, FindsGainWithANumericCovariate) {
  const auto o = run([](const Names& n) {
    return J(R"({"effect":"gain","depends_on":")" + n.num + R"(","covariate_type":"numeric","center":12,"values":[[0.02]]})");
  }, "seen|mean", false, 10, 20);
  expect_rates(o, false);
}

TEST(Diagnose, FindsNoiseScale) {
  const auto o = run([](const Names& n) {
    return J(R"({"effect":"noise_scale","target":"odometry","depends_on":")" + n.cat + R"(","levels":["carpet","tile","wood"],"values":[[0.5],[0],[0]]})");
  }, "odometry|noise", true, 10, 20);
  expect_rates(o);
}

TEST(Diagnose, FindsBacklash) {
  const auto o = run([](const Names&) {
    return J(R"({"effect":"backlash","actions":["turn_left","turn_right"],"depends_on":"previous_action","values":[[0],[0],[-0.04],[-0.04]]})");
  }, "unseen|mean", true, 10, 20, false, "previous_action/action_x_previous", 0);
  expect_rates(o, false);
}

TEST(Diagnose, FindsOdometryDrift) {
  const auto o = run([](const Names&) {
    return J(R"({"effect":"odometry_drift","values":[[0.0004, 0.0003, 0.0002]]})");
  }, "odometry_drift", true, 10, 20, false, "none");
  expect_rates(o);
}

TEST(Diagnose, FindsSlope) {
  const auto o = run([](const Names&) {
    return J(R"({"effect":"slope","depends_on":"heading","values":[[0.002, -0.0015]]})");
  }, "slope,unseen|mean", true, 10, 20, false, "heading");
  expect_rates(o);
}

TEST(Diagnose, FindsCollisionSlide) {
  const auto o = run([](const Names&) {
    return J(R"({"effect":"collision_slide","actions":["forward"],"depends_on":"collided","values":[[-0.3, 0.5]]})");
  }, "collision_slide,unseen|mean", true, 10, 20, true, "collided");
  expect_rates(o);
}

TEST(Diagnose, FindsBias) {
  const auto o = run([](const Names&) {
    return J(R"({"effect":"bias","actions":["forward"],"values":[[0, 0.002, 0.0]]})");
  }, "seen|mean", true, 10, 20, false, "none", 1);
  expect_rates(o, false);
}

TEST(Diagnose, FindsOdometryScale) {
  const auto o = run([](const Names&) {
    return J(R"({"effect":"scale","target":"odometry","values":[[0.01]]})");
  }, "odometry|mean", true, 10, 20, false, "none");
  expect_rates(o);
}

TEST(Diagnose, FindsMixture) {
  const auto o = run([](const Names&) {
    return J(R"({"effect":"mixture","actions":["forward"],"values":[[0.15, 0.225, 0.0, 0.0, 4e-5, 0, 0, 2e-5, 0, 1e-6]]})");
  }, "mixture", true, 10, 20, false, "none");
  expect_rates(o, false);
}

TEST(Diagnose, NullLogsFindNothing) {
  int found = 0;
  for (int s = 0; s < 20; ++s) {
    Names n;
    const auto like = synth::make_like(covariates(static_cast<uint64_t>(s), n), 15, 100, 500 + static_cast<uint64_t>(s), s % 2 == 0);
    const auto log = simulate(motion::MotionModel::builtin("locobot"), like, 700 + static_cast<uint64_t>(s));
    DiagnoseOptions opt;
    opt.max_effects = 0;
    const auto d = diagnose(motion::MotionModel::builtin("locobot"), log, synth::heldout_split(log), opt);
    found += d.missing_effect_found;
    if (d.missing_effect_found) ADD_FAILURE() << "seed " << s << ": " << d.conclusion;
    EXPECT_FALSE(d.conclusion.empty());
  }
  EXPECT_LE(found, 1) << "false discoveries in 20 null logs";
}

TEST(Diagnose, SaysWhenTwoCovariatesCannotBeToldApart) {
  // Two identical covariates under different names: the tool must not pick one silently.
  std::vector<synth::CovSpec> covs = {{"floor_a", true, {"x", "y"}}};
  auto like = synth::make_like(covs, 20, 100, 3);
  like.schema.categorical.push_back({"floor_b", like.schema.categorical[0].levels});
  like.covariate_order.push_back("floor_b");
  std::vector<int32_t> codes;
  for (size_t r = 0; r < like.rows.size(); ++r) codes.push_back(like.codes[r]), codes.push_back(like.codes[r]);
  like.codes = codes;
  motion::MotionModel truth = motion::MotionModel::builtin("locobot");
  truth.effects.push_back(motion::Effect::from_json(J(R"({"effect":"slip","actions":["forward"],"depends_on":"floor_a","levels":["x","y"],"values":[[-0.02],[0]]})")));
  const auto log = simulate(truth, like, 9);
  DiagnoseOptions opt;
  opt.max_effects = 1;
  const auto d = diagnose(motion::MotionModel::builtin("locobot"), log, synth::heldout_split(log), opt);
  EXPECT_TRUE(d.missing_effect_found);
  ASSERT_FALSE(d.indistinguishable_from.empty()) << d.conclusion;
  EXPECT_NE(d.conclusion.find("cannot tell apart"), std::string::npos);
  const auto j = d.to_json();
  EXPECT_TRUE(j.contains("candidates") && j["candidates"][0].contains("spec") && j["candidates"][0].contains("delta_bic"));
  EXPECT_TRUE(j["baseline"].contains("heldout_nll_per_step"));
  // The ladder's held-out NLL falls with the added effect.
  ASSERT_GE(d.ladder.size(), 2u);
  EXPECT_LT(d.ladder[1].heldout_nll_per_step, d.ladder[0].heldout_nll_per_step);
}

TEST(Diagnose, OffersNoSecondDriftBesideOneTheModelHas) {
  // A model holds at most one odometry drift: offered beside one, the candidate could only fail to fit (it did,
  // as a "candidate failed" warning on every rung after a drift on the real logs).
  const auto like = synth::make_like({{"floor", true, {"tile", "carpet"}}}, 6, 50, 4);
  const auto log = simulate(motion::MotionModel::builtin("locobot"), like, 4);
  const StepSet train = make_step_set(log, std::vector<bool>(log.episodes.size(), true));
  const auto drifts = [](const std::vector<motion::Effect>& c) {
    return std::count_if(c.begin(), c.end(), [](const motion::Effect& e) { return e.kind == motion::EffectKind::OdometryDrift; });
  };
  motion::MotionModel model = motion::MotionModel::builtin("locobot");
  EXPECT_EQ(drifts(candidate_effects(model, train, {})), 1);
  model.effects.push_back(motion::Effect::from_json(J(R"({"effect":"odometry_drift","values":[[1e-4,1e-4,1e-4]]})")));
  model.validate();
  EXPECT_EQ(drifts(candidate_effects(model, train, {})), 0);
}
