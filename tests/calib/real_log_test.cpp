// `diagnose` on logs of real robots that none of our generators made: five iRobot Creates of the UTIAS MRCLAM
// dataset with Vicon truth and their commanded velocities as the odometry (tests/calib/data/mrclam). The base is
// refitted from one run (dataset 6), the diagnosis runs on another (dataset 7), as a user would calibrate.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <optional>

#include <nlohmann/json.hpp>

#include "calib/diagnose.h"
#include "calib/refine.h"
#include "common/files.h"
#include "tests/calib/claims.h"
#include "tests/calib/planted.h"
#include "tests/support/scratch.h"

using namespace ans;
using namespace ans::calib;
using namespace ans::calib::planted;

namespace {

std::string fixture(const std::string& name) { return std::string(ANS_SOURCE_DIR) + "/tests/calib/data/mrclam/" + name; }

const motion::MotionModel& base_from_dataset6() {
  static const motion::MotionModel base = refit_base_of(fixture("mrclam6.csv.gz"));
  return base;
}

bool depends_on_previous_action(const motion::Effect& e) {
  return e.dependency == motion::DependencyType::PreviousAction || e.dependency == motion::DependencyType::ActionPrevious;
}

// The robots' model as a user who calibrated them on dataset 6 holds it: the refitted base and the first rungs of
// its own diagnosis (the windows' forward hinge on cmd_v, the reversal lag, an unseen mode of every action;
// ANS_REAL_CAL_RUNGS, default 3). A change planted later is what that model lacks, ahead of the real structure
// the bare base also lacks.
const motion::MotionModel& calibrated_on_dataset6() {
  static const motion::MotionModel model = [] {
    const MeasurementLog log = read_logs({fixture("mrclam6.csv.gz")}, false);
    DiagnoseOptions opt;
    opt.max_effects = env_int("ANS_REAL_CAL_RUNGS", 3);
    return diagnose(base_from_dataset6(), log, every_third(log), opt).fitted;
  }();
  return model;
}

Diagnosis diagnose_planted(const Plant& plant, uint32_t seed, int max_effects, bool calibrated = false) {
  return planted::diagnose_planted(plant, seed, max_effects, fixture("mrclam7.csv.gz"),
                                   calibrated ? calibrated_on_dataset6() : base_from_dataset6());
}

}  // namespace

TEST(RealLogs, TheLagAfterACommandReversalIsNamedUnseenAndItsFitLowersHeldOutNllAndDrift) {
  // A Create told to turn the other way keeps turning the old way for part of the next half second; the command
  // stream (the odometry here) cannot see it, so the change is unseen, by action x previous action.
  const MeasurementLog log = read_logs({fixture("mrclam7.csv.gz")}, false);
  DiagnoseOptions opt;
  opt.max_effects = 1;
  const Diagnosis d = diagnose(base_from_dataset6(), log, every_third(log), opt);
  ASSERT_TRUE(d.missing_effect_found) << d.conclusion;
  ASSERT_EQ(d.ladder.size(), 2u);
  const motion::Effect& e = d.fitted.effects.back();
  EXPECT_EQ(e.channel, motion::Channel::Unseen) << e.label();
  EXPECT_TRUE(depends_on_previous_action(e)) << e.label();
  EXPECT_NE(e.form, motion::Form::Noise) << "a mean change, not a spread change: " << e.label();
  EXPECT_LT(d.ladder[1].heldout_nll_per_step, d.ladder[0].heldout_nll_per_step);
  EXPECT_LT(d.ladder[1].drift50_m, d.ladder[0].drift50_m);
  print_ladder(d);
}

TEST(RealLogs, ASlipPlantedInRealMotionIsNamedOnItsFloorAndTheDecoysAreNot) {
  // The second rung is the real reversal lag (the test above); one rung keeps CI short.
  const Diagnosis d = diagnose_planted(plants()[0], 7, 1);
  ASSERT_TRUE(d.missing_effect_found) << d.conclusion;
  bool floor = false;
  std::string ladder;
  for (const motion::Effect* r : rungs(d)) {
    const motion::Effect& e = *r;
    ladder += e.label() + "; ";
    for (const auto& decoy : kDrawnColumns) {
      if (decoy != "floor") {
        EXPECT_NE(e.depends_on, decoy) << ladder;
      }
    }
    const bool offset = e.form == motion::Form::Offset && e.component == 0;
    const bool scale = e.form == motion::Form::Scale && e.component <= 0;
    if (e.depends_on != "floor" || e.channel != motion::Channel::Unseen || !(offset || scale)) continue;
    floor = true;
    // 10 % of each forward step on carpet (29.5 mm on average), nothing on tile; as an offset or a scale.
    for (size_t l = 0; l < e.levels.size(); ++l) {
      const double want = e.levels[l] == "carpet" ? (offset ? -0.00295 : -0.1) : 0.0;
      EXPECT_NEAR(e.values[l], want, offset ? 0.0008 : 0.027) << e.levels[l] << ": " << ladder;
    }
  }
  EXPECT_TRUE(floor) << ladder;
  print_ladder(d);
  for (size_t r = 1; r < d.ladder.size(); ++r)
    EXPECT_LT(d.ladder[r].heldout_nll_per_step, d.ladder[r - 1].heldout_nll_per_step) << "rung " << r;
}

// A column drawn once per episode has as many independent values as there are episodes, and the real robots'
// runs differ from one another: by level it can fit the train episodes' own differences. Found at the fourth rung
// of a six-rung ladder on the payload plant: an extra unseen mode of x by the decoy `zone` (delta BIC -2835). Its
// dependence must then gain nothing on the held-out episodes over the same mode without it, while the carpet's
// slip by floor keeps its dependence.
TEST(RealLogs, ADependenceOnADecoyDrawnPerEpisodeIsDroppedAndTheFloorIsKept) {
  const auto candidate = [](const Plant& plant, const std::string& effect_json, std::optional<Candidate>& flat) {
    const auto path = ans::testing::scratch_path("mrclam7_flat_" + plant.name + ".csv");
    write_text_file(path, with_plant(plant, 11, fixture("mrclam7.csv.gz")));
    const MeasurementLog log = read_logs({path.string()}, false);
    const auto held = every_third(log);
    std::vector<bool> train_eps(held.size());
    for (size_t e = 0; e < held.size(); ++e) train_eps[e] = !held[e];
    const StepSet train = make_step_set(log, train_eps), heldout = make_step_set(log, held);
    const motion::MotionModel& base = base_from_dataset6();
    const motion::BoundModel b = base.bind(log.schema);
    const auto base_train = step_log_likelihoods(b, train), base_held = step_log_likelihoods(b, heldout);
    const DiagnoseOptions opt;
    const Candidate pick = score_fitted(
        base, fit_effect(base, motion::Effect::from_json(nlohmann::json::parse(effect_json)), train, base_train),
        train, heldout, base_train, base_held, opt);
    flat = flat_unless_dependence_holds(base, pick, train, heldout, base_train, base_held, opt);
    std::printf("  %s: train dBIC %.1f, held-out dNLL/step %.5f%s\n", pick.fit.effect.label().c_str(), pick.delta_bic,
                pick.heldout_delta_nll_per_step,
                flat ? (", flat " + std::to_string(flat->heldout_delta_nll_per_step)).c_str() : "");
    return pick;
  };
  std::optional<Candidate> flat;
  const Candidate zone = candidate(plants()[4], R"({"effect": "term", "channel": "unseen", "form": "mode",
      "component": "x", "actions": ["forward", "turn_left", "turn_right"], "depends_on": "zone",
      "levels": ["a", "b", "c"], "values": [[0, 0], [0, 0], [0, 0]]})", flat);
  ASSERT_TRUE(flat.has_value()) << "the mode by zone kept its dependence";
  EXPECT_EQ(flat->fit.effect.dependency, motion::DependencyType::None) << flat->fit.effect.label();
  EXPECT_EQ(flat->fit.effect.form, motion::Form::Mode);
  const Candidate floor = candidate(plants()[0], R"({"effect": "term", "channel": "unseen", "form": "offset",
      "component": "x", "actions": ["forward"], "depends_on": "floor", "levels": ["tile", "carpet"],
      "values": [[0], [0]]})", flat);
  EXPECT_TRUE(floor.significant);
  EXPECT_FALSE(flat.has_value()) << "the slip by floor lost its dependence to " << flat->fit.effect.label();
}

// A motor gain of +-4 % along the battery's voltage, which the encoders see. On this draw of the columns (the
// second of the table's) the derivatives at zero under the base's sharp forward component saw nothing of the
// linear change (-H not even definite), the fit from zero stopped at -3989, and an odometry drift of every action
// (-21975) came first. The screen now scores a slope at its far sizes too and the fit also starts from the best.
TEST(RealLogs, AGainAlongTheBatteryVoltageUnderASharpBaseIsScreenedAtItsFarSlope) {
  const Diagnosis d = diagnose_planted(plants()[2], 12, 1);
  ASSERT_TRUE(d.missing_effect_found) << d.conclusion;
  const motion::Effect& e = d.fitted.effects.back();
  EXPECT_EQ(e.channel, motion::Channel::Seen) << e.label();
  EXPECT_EQ(e.depends_on, "battery_v") << e.label();
  EXPECT_EQ(e.shape, motion::Shape::Linear) << e.label();
  EXPECT_TRUE(e.form == motion::Form::Offset || e.form == motion::Form::Scale) << e.label();
  // 4 % per volt: of all three components as a scale, or of the mean 29.5 mm forward step (1.2 mm) as an offset.
  if (e.form == motion::Form::Scale) {
    EXPECT_NEAR(e.values[1], 0.04, 0.01) << e.label();
  } else if (e.component == 0) {
    EXPECT_NEAR(e.values[1], 0.0012, 0.0004) << e.label();
  }
  std::printf("  %s %s\n", e.label().c_str(), e.to_json()["values"].dump().c_str());
  bool drift_candidate = false;
  for (const auto& c : d.candidates)
    if (c.fit.effect.kind == motion::EffectKind::OdometryDrift) drift_candidate = c.delta_bic > d.candidates[0].delta_bic;
  EXPECT_TRUE(drift_candidate) << "the drift is still a candidate, behind the gain";
  EXPECT_LT(d.ladder[1].heldout_nll_per_step, d.ladder[0].heldout_nll_per_step);
  print_ladder(d);
}

// Causes planted in the real motion (plants()), each over ANS_REAL_SEEDS draws of the columns (default 1;
// ANS_REAL_TABLE=1 prints the table of docs/CALIBRATION.md). Named right: a rung of the first ANS_REAL_RUNGS
// (default 2; the real reversal lag and the windows' structure compete) claims the plant's channel, covariate and
// form. No rung may depend on a drawn column that is not the plant's, and the null plant names none.
// ANS_REAL_BASE=calibrated diagnoses against calibrated_on_dataset6() instead of the bare refitted base.
// ANS_REAL_PLANTS (comma-separated names, or "all") picks the plants; by default the odometry's turn gain (an
// odometry cause the seen channel once took) and the null plant, to keep CI short (carpet_slip has its own test).
TEST(RealLogs, CausesPlantedInEachChannelAreNamedAndNoDecoyIs) {
  const int seeds = env_int("ANS_REAL_SEEDS", 1), max_rungs = env_int("ANS_REAL_RUNGS", 2);
  const bool table = env_int("ANS_REAL_TABLE", 0) != 0;
  const char* base = std::getenv("ANS_REAL_BASE");
  const bool calibrated = base && std::string(base) == "calibrated";
  int right = 0, runs = 0;
  for (const Plant& plant : plants()) {
    if (!chosen("ANS_REAL_PLANTS", "odometry_turn_gain,null", plant)) continue;
    for (int s = 0; s < seeds; ++s) {
      const Diagnosis d = diagnose_planted(plant, 11 + static_cast<uint32_t>(s), max_rungs, calibrated);
      ++runs;
      right += expect_named_right(plant, s, d, table);
    }
  }
  std::printf("real logs, planted causes named right: %d / %d\n", right, runs);
}

// A load off centre that yaws each forward step by 3 mrad per kg. Against the bare base the real reversal lag takes
// its mean and the real windows' structure keeps its slope out of ten rungs (docs/CALIBRATION.md); against the
// model of a user who calibrated the robots first, it is the first rung, unseen, by payload_kg, a mean change.
TEST(RealLogs, APayloadPullIsTheFirstRungAgainstTheRobotsCalibratedModel) {
  const Plant pull = plants()[1];
  ASSERT_EQ(pull.name, "payload_pull");
  const Diagnosis d = diagnose_planted(pull, 11, 1, true);
  ASSERT_TRUE(d.missing_effect_found) << d.conclusion;
  const motion::Effect& e = d.fitted.effects.back();
  EXPECT_TRUE(matches(claim_of(e), pull.truth)) << e.label();
  EXPECT_LT(d.ladder[1].heldout_nll_per_step, d.ladder[0].heldout_nll_per_step);
  print_ladder(d);
}
