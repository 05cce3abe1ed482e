// `diagnose` scored on causes it was not built from: logs of the mechanism-level robot (mechanism.h), diagnosed
// against a base model refitted from a null log of the same robot, as a user would build one for a new robot.
// ANS_MECH_SEEDS (default 1) sets the seeds per mechanism (from ANS_MECH_FIRST_SEED, default 0); ANS_MECH_TABLE=1
// prints the confusion table
// (docs/CALIBRATION.md).
#include <gtest/gtest.h>

#include <cstdio>
#include <map>

#include "calib/base_fit.h"
#include "calib/diagnose.h"
#include "tests/calib/claims.h"
#include "tests/calib/mechanism.h"

using namespace ans;
using namespace ans::calib;

namespace {

// 60 train + 30 held-out episodes of 100 steps (6,000 / 3,000 steps); base refitted from a 60-episode null log.
Diagnosis diagnose_mechanisms(const std::vector<mech::Mechanism>& hidden, uint64_t seed, int max_effects,
                              bool base_uncertainty = true) {
  const mech::Robot robot;
  // The base depends only on the seed: the mechanisms of one test share it, refitted once.
  static std::map<uint64_t, motion::MotionModel> bases;
  if (!bases.count(seed)) {
    mech::Scenario null_run;
    null_run.episodes = 60;
    null_run.seed = 5000 + seed;
    const auto null_log = mech::generate(robot, null_run);
    bases.emplace(seed, refit_base(motion::MotionModel::builtin("ideal"),
                                   make_step_set(null_log, std::vector<bool>(null_log.episodes.size(), true)))
                            .model);
  }
  const motion::MotionModel& base = bases.at(seed);
  mech::Scenario s;
  s.hidden = hidden;
  s.episodes = 90;
  s.seed = seed;
  const auto log = mech::generate(robot, s);
  std::vector<bool> held(log.episodes.size(), false);
  for (size_t e = 60; e < held.size(); ++e) held[e] = true;
  DiagnoseOptions opt;
  opt.max_effects = max_effects;
  opt.base_uncertainty = base_uncertainty;
  auto d = diagnose(base, log, held, opt);
  if (env_int("ANS_MECH_TABLE", 0) >= 2) {
    for (const auto& e : base.effects) std::printf("  base: %s %s\n", e.label().c_str(), e.to_json()["values"].dump().c_str());
    for (size_t i = 0; i < d.candidates.size() && i < static_cast<size_t>(env_int("ANS_MECH_CANDS", 6)); ++i)
      std::printf("  cand %zu: %s %s dBIC %.1f held %.4f\n", i, d.candidates[i].fit.effect.label().c_str(), d.candidates[i].fit.effect.to_json()["values"].dump().c_str(),
                  d.candidates[i].delta_bic, d.candidates[i].heldout_delta_nll_per_step);
  }
  return d;
}


// Diagnoses each mechanism of the list over ANS_MECH_SEEDS seeds; expects >= 90 % named right (channel, covariate
// and form of the first effect the ladder adds) and a held-out gain wherever something was found.
void expect_named_right(const std::vector<mech::Mechanism>& mechanisms) {
  const int seeds = env_int("ANS_MECH_SEEDS", 1), first_seed = env_int("ANS_MECH_FIRST_SEED", 0);
  const bool table = env_int("ANS_MECH_TABLE", 0) != 0;
  int right = 0, runs = 0, held_gain = 0, found = 0;
  for (const auto m : mechanisms) {
    const auto truths = mech::truth(m);
    for (int s = first_seed; s < first_seed + seeds; ++s) {
      const Diagnosis d = diagnose_mechanisms({m}, 100 + static_cast<uint64_t>(s), 1);
      ++runs;
      std::string got = "nothing found";
      bool ok = false;
      if (d.missing_effect_found && d.ladder.size() >= 2) {
        ++found;
        const Claim c = claim_of(d.fitted.effects.back());
        got = c.text();
        for (const auto& t : truths) ok |= matches(c, t);
        held_gain += d.ladder[1].heldout_nll_per_step < d.ladder[0].heldout_nll_per_step;
      }
      right += ok;
      if (!ok) ADD_FAILURE() << mech::name(m) << " seed " << s << ": got " << got << "; " << d.conclusion;
      if (table) std::printf("| %s | %d | %s | %s |\n", std::string(mech::name(m)).c_str(), s, got.c_str(), ok ? "right" : "WRONG");
    }
  }
  std::printf("named right: %d / %d; held-out NLL fell in %d of %d found\n", right, runs, held_gain, found);
  EXPECT_GE(right * 10, runs * 9);
  EXPECT_EQ(held_gain, found);
}

}  // namespace

TEST(MechanismDiagnosis, NamesUnseenCauses) {
  using M = mech::Mechanism;
  expect_named_right({M::SurfaceSlip, M::SurfaceSlipJitter, M::Backlash, M::ThresholdSlip, M::PayloadPull, M::FloorSlope,
                      M::WheelAsymmetry, M::Bumps, M::TemperatureRadius, M::Collision});
}

TEST(MechanismDiagnosis, NamesSeenCauses) {
  using M = mech::Mechanism;
  expect_named_right({M::BatteryGain, M::BatterySaturation, M::Latency});
}

TEST(MechanismDiagnosis, NamesOdometryCauses) {
  using M = mech::Mechanism;
  expect_named_right({M::GyroDrift, M::WrongWheelRadius, M::WrongTrackWidth, M::EncoderGlitch});
}

TEST(MechanismDiagnosis, NullLogsWithDecoysRaiseNoAlarm) {
  const int seeds = env_int("ANS_MECH_SEEDS", 1) * 2, first_seed = env_int("ANS_MECH_FIRST_SEED", 0);
  int alarms = 0;
  for (int s = first_seed; s < first_seed + seeds; ++s) {
    const Diagnosis d = diagnose_mechanisms({}, 900 + static_cast<uint64_t>(s), 0);
    alarms += d.missing_effect_found;
    if (d.missing_effect_found) ADD_FAILURE() << "seed " << s << ": " << d.conclusion;
  }
  EXPECT_EQ(alarms, 0);
}

// Two logs of one robot differ by sampling error, and so does a base refitted from one of them. Null seed 16:
// taken as exact, the base's odometry spread of the turns is off enough for a noise scale to pass (delta BIC
// -16.7); weighed against the base's own 6,000 steps, nothing is found.
TEST(MechanismDiagnosis, ARefittedBaseIsWeighedAgainstItsOwnSamplingError) {
  const Diagnosis exact = diagnose_mechanisms({}, 916, 0, false);
  EXPECT_TRUE(exact.missing_effect_found) << exact.conclusion;
  const Diagnosis weighed = diagnose_mechanisms({}, 916, 0, true);
  EXPECT_FALSE(weighed.missing_effect_found) << weighed.conclusion;
  EXPECT_EQ(weighed.base_fitted_on_steps, 6000u);
  EXPECT_NE(weighed.conclusion.find("fitted on 6000 steps"), std::string::npos) << weighed.conclusion;
  EXPECT_EQ(exact.base_fitted_on_steps, 0u);
}

// EM stops short along the spreads when the odometry's own error is tiny next to the unseen noise; the base of
// null seed 19 has mixtures (two odometry components for turn_left) and is left at its own maximum there: no
// noise scale of any channel and turn gains on the very log it was fitted on.
TEST(RefitBase, LeavesNoSpreadToGainOnItsOwnLog) {
  const mech::Robot robot;
  mech::Scenario s;
  s.episodes = 60;
  s.seed = 5919;  // the base of null seed 19 (5000 + 900 + 19)
  const auto log = mech::generate(robot, s);
  const auto steps = make_step_set(log, std::vector<bool>(log.episodes.size(), true));
  const auto base = refit_base(motion::MotionModel::builtin("ideal"), steps).model;
  bool mixtures = false;
  for (const auto& am : base.actions) mixtures |= am.actuation.components.size() > 1 || am.odometry.components.size() > 1;
  ASSERT_TRUE(mixtures) << "the case under test: a base with mixtures";
  const auto base_ll = step_log_likelihoods(base.bind(log.schema), steps);
  for (const auto ch : {motion::Channel::Seen, motion::Channel::Unseen, motion::Channel::Odometry})
    for (const uint8_t mask : {uint8_t{2}, uint8_t{4}, uint8_t{6}}) {
      motion::Effect e;
      e.kind = motion::EffectKind::Term;
      e.channel = ch;
      e.target = ch == motion::Channel::Odometry ? motion::Target::Odometry : motion::Target::Actuation;
      e.form = motion::Form::Noise;
      e.component = -1;
      e.actions_mask = mask;
      e.values.assign(static_cast<size_t>(e.blocks() * e.params_per_block()), 0.0);
      const FittedEffect f = fit_effect(base, e, steps, base_ll);
      EXPECT_LT(f.delta_ll, 3.0) << e.label();
    }
}

TEST(MechanismDiagnosis, TheLadderFindsTwoAndThreeSimultaneousCauses) {
  const std::vector<std::vector<mech::Mechanism>> compounds = {
      {mech::Mechanism::Backlash, mech::Mechanism::WrongWheelRadius},
      {mech::Mechanism::SurfaceSlip, mech::Mechanism::BatteryGain, mech::Mechanism::WrongTrackWidth},
  };
  const int seed = env_int("ANS_MECH_COMPOUND_SEED", 300);
  for (const auto& hidden : compounds) {
    const Diagnosis d = diagnose_mechanisms(hidden, static_cast<uint64_t>(seed),
                                            static_cast<int>(hidden.size()) + 1);
    int named = 0;
    std::vector<Claim> found;
    for (size_t k = d.fitted.effects.size() - (d.ladder.size() - 1); k < d.fitted.effects.size(); ++k)
      found.push_back(claim_of(d.fitted.effects[k]));
    std::string names, got;
    for (const auto m : hidden) names += std::string(mech::name(m)) + " ";
    for (const auto& c : found) got += c.text() + "; ";
    for (size_t r = 1; r < d.ladder.size(); ++r) got += "\n  rung " + std::to_string(r) + ": " + d.ladder[r].added;
    for (const auto m : hidden) {
      bool any = false;
      for (const auto& t : mech::truth(m))
        for (const auto& c : found) any |= matches(c, t);
      named += any;
      if (!any) std::printf("%s: %s not in the ladder\n", names.c_str(), std::string(mech::name(m)).c_str());
    }
    // Two causes: both; three: all three (seeds 300-302; ctest runs 300). On 301 the wrong track width was named
    // unseen / none up to the eleventh session's code (docs/CALIBRATION.md, Limits). Other seeds
    // (ANS_MECH_COMPOUND_SEED) may lose one.
    const bool all_expected = seed >= 300 && seed <= 302;
    EXPECT_GE(named, all_expected ? static_cast<int>(hidden.size()) : 2) << names << ": " << got;
    // Each rung lowers the held-out NLL.
    for (size_t r = 1; r < d.ladder.size(); ++r)
      EXPECT_LT(d.ladder[r].heldout_nll_per_step, d.ladder[r - 1].heldout_nll_per_step) << names << " rung " << r;
    std::printf("%s-> %s\n", names.c_str(), got.c_str());
  }
}
