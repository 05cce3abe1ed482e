// `diagnose` on logs of real robots that none of our generators made: five iRobot Creates of the UTIAS MRCLAM
// dataset with Vicon truth and their commanded velocities as the odometry (tests/calib/data/mrclam). The base is
// refitted from one run (dataset 6), the diagnosis runs on another (dataset 7), as a user would calibrate.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <optional>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <sstream>

#include <nlohmann/json.hpp>

#include "calib/base_fit.h"
#include "calib/diagnose.h"
#include "calib/refine.h"
#include "common/files.h"
#include "tests/calib/claims.h"
#include "tests/support/scratch.h"

using namespace ans;
using namespace ans::calib;

namespace {

std::string fixture(const std::string& name) { return std::string(ANS_SOURCE_DIR) + "/tests/calib/data/mrclam/" + name; }

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::istringstream in(line);
  for (std::string cell; std::getline(in, cell, ',');) out.push_back(cell);
  return out;
}

// Every third episode held out.
std::vector<bool> every_third(const MeasurementLog& log) {
  std::vector<bool> held(log.episodes.size());
  for (size_t e = 0; e < held.size(); ++e) held[e] = e % 3 == 0;
  return held;
}

const motion::MotionModel& base_from_dataset6() {
  static const motion::MotionModel base = [] {
    const MeasurementLog log = read_logs({fixture("mrclam6.csv.gz")}, false);
    BaseFitOptions opt;
    opt.max_components = 2;  // keeps the tests quick (4 by default: the same findings, ~3x the time)
    return refit_base(motion::MotionModel::builtin("ideal"),
                      make_step_set(log, std::vector<bool>(log.episodes.size(), true)), opt)
        .model;
  }();
  return base;
}

bool depends_on_previous_action(const motion::Effect& e) {
  return e.dependency == motion::DependencyType::PreviousAction || e.dependency == motion::DependencyType::ActionPrevious;
}

void print_ladder(const Diagnosis& d) {
  for (const auto& r : d.ladder)
    std::printf("  %-70s dBIC %9.1f  held-out NLL/step %.4f  drift@50 %.3f m\n", r.added.empty() ? "(base)" : r.added.c_str(),
                r.delta_bic, r.heldout_nll_per_step, r.drift50_m);
}

// Columns drawn per episode of dataset 7, so that a planted cause has a covariate and the others are decoys.
struct EpisodeColumns {
  std::string floor, zone;  // tile / carpet; a / b / c
  double payload_kg = 0, battery_v = 12, humidity = 50;
};

// A cause planted in the real motion: it changes the window's truth increment `u` and, when the encoders would see
// it, the odometry increment `v` (here the commands integrated) of one step; `truth` is what diagnose should name.
struct Plant {
  std::string name;
  mech::Truth truth;
  std::function<void(const EpisodeColumns&, const std::string& action, Pose2& u, Pose2& v)> apply;
};

std::vector<Plant> plants() {
  return {
      // 10 % less travel on carpet (29.5 mm of the mean forward step), the commands unchanged.
      {"carpet_slip", {"unseen", "floor", "mean", "x", {"forward"}},
       [](const EpisodeColumns& c, const std::string& a, Pose2& u, Pose2&) {
         if (c.floor == "carpet" && a == "forward") u.x *= 0.9;
       }},
      // A load off centre yaws each forward step by 3 mrad per kg (0 to 4 kg), unseen by the commands.
      {"payload_pull", {"unseen", "payload_kg", "mean", "theta", {"forward"}},
       [](const EpisodeColumns& c, const std::string& a, Pose2& u, Pose2&) {
         if (a == "forward") u.theta += 0.003 * c.payload_kg;
       }},
      // Motor gain with battery voltage, +-4 % over 11-13 V, which the encoders (the odometry) see.
      {"battery_gain", {"seen", "battery_v", "mean", "", {}},
       [](const EpisodeColumns& c, const std::string&, Pose2& u, Pose2& v) {
         const double g = 1.0 + 0.04 * (c.battery_v - 12.0);
         u = Pose2{u.x * g, u.y * g, u.theta * g};
         v = Pose2{v.x * g, v.y * g, v.theta * g};
       }},
      // The odometry over-reports every turn by 6 % (a wrong track width), the motion unchanged.
      {"odometry_turn_gain", {"odometry", "none", "mean", "theta", {"turn_left", "turn_right"}},
       [](const EpisodeColumns&, const std::string& a, Pose2&, Pose2& v) {
         if (a != "forward") v.theta *= 1.06;
       }},
      // Nothing planted: the drawn columns are all decoys, and no rung may depend on one.
      {"null", {}, [](const EpisodeColumns&, const std::string&, Pose2&, Pose2&) {}},
  };
}

const std::vector<std::string> kDrawnColumns = {"floor", "zone", "payload_kg", "battery_v", "humidity"};

// Dataset 7 with the drawn columns and `plant` applied: the truth and the odometry re-integrated from their
// changed increments.
std::string with_plant(const Plant& plant, uint32_t seed) {
  std::istringstream in(read_text_or_gz_file(fixture("mrclam7.csv.gz")));
  std::ostringstream out;
  out.precision(9);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::string line, episode;
  EpisodeColumns cols;
  Pose2 truth_before, odom_before, truth_planted, odom_planted;
  bool header = true;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    if (header) {
      out << line;
      for (const auto& c : kDrawnColumns) out << "," << c;
      out << "\n";
      header = false;
      continue;
    }
    auto c = split(line);
    const Pose2 truth{std::stod(c[3]), std::stod(c[4]), std::stod(c[5])};
    const Pose2 odom{std::stod(c[6]), std::stod(c[7]), std::stod(c[8])};
    if (c[0] != episode) {
      episode = c[0];
      cols.floor = rng() % 2 ? "carpet" : "tile";
      cols.zone = std::string(1, static_cast<char>('a' + rng() % 3));
      cols.payload_kg = 4.0 * unit(rng);
      cols.battery_v = 11.0 + 2.0 * unit(rng);
      cols.humidity = 20.0 + 60.0 * unit(rng);
      truth_planted = truth;
      odom_planted = odom;
    } else {
      Pose2 u = truth_before.between(truth), v = odom_before.between(odom);
      plant.apply(cols, c[2], u, v);
      truth_planted = truth_planted * u;
      odom_planted = odom_planted * v;
    }
    truth_before = truth;
    odom_before = odom;
    out << c[0] << "," << c[1] << "," << c[2] << "," << truth_planted.x << "," << truth_planted.y << ","
        << truth_planted.theta << "," << odom_planted.x << "," << odom_planted.y << "," << odom_planted.theta;
    for (size_t k = 9; k < c.size(); ++k) out << "," << c[k];
    out << "," << cols.floor << "," << cols.zone << "," << cols.payload_kg << "," << cols.battery_v << ","
        << cols.humidity << "\n";
  }
  return out.str();
}

// ANS_REAL_KEEP=<folder>: the planted log split as the tests split it and the base, for `ans calib diagnose
// --model <plant>_<seed>_base.json --log <plant>_<seed>_train.csv --heldout <plant>_<seed>_heldout.csv`.
void keep_for_the_cli(const Plant& plant, uint32_t seed, const std::string& text) {
  const char* dir = std::getenv("ANS_REAL_KEEP");
  if (!dir || !*dir) return;
  const std::string stem = std::string(dir) + "/" + plant.name + "_" + std::to_string(seed);
  std::istringstream in(text);
  std::string line, header, episode;
  std::getline(in, header);
  std::ostringstream train, held;
  train << header << "\n";
  held << header << "\n";
  int index = -1;
  while (std::getline(in, line)) {
    const std::string ep = line.substr(0, line.find(','));
    if (ep != episode) episode = ep, ++index;
    (index % 3 == 0 ? held : train) << line << "\n";  // every_third()
  }
  write_text_file(stem + "_train.csv", train.str());
  write_text_file(stem + "_heldout.csv", held.str());
  base_from_dataset6().save(stem + "_base.json");
}

Diagnosis diagnose_planted(const Plant& plant, uint32_t seed, int max_effects) {
  const auto path = ans::testing::scratch_path("mrclam7_" + plant.name + "_" + std::to_string(seed) + ".csv");
  const std::string text = with_plant(plant, seed);
  keep_for_the_cli(plant, seed, text);
  write_text_file(path, text);
  const MeasurementLog log = read_logs({path.string()}, false);
  DiagnoseOptions opt;
  opt.max_effects = max_effects;
  return diagnose(base_from_dataset6(), log, every_third(log), opt);
}

// The effects the ladder added, first rung first.
std::vector<const motion::Effect*> rungs(const Diagnosis& d) {
  std::vector<const motion::Effect*> out;
  for (size_t k = d.fitted.effects.size() - (d.ladder.size() - 1); k < d.fitted.effects.size(); ++k)
    out.push_back(&d.fitted.effects[k]);
  return out;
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
    write_text_file(path, with_plant(plant, 11));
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
// ANS_REAL_PLANTS (comma-separated names, or "all") picks the plants; by default the odometry's turn gain (an
// odometry cause the seen channel once took) and the null plant, to keep CI short (carpet_slip has its own test).
TEST(RealLogs, CausesPlantedInEachChannelAreNamedAndNoDecoyIs) {
  const int seeds = env_int("ANS_REAL_SEEDS", 1), max_rungs = env_int("ANS_REAL_RUNGS", 2);
  const bool table = env_int("ANS_REAL_TABLE", 0) != 0;
  const char* pick = std::getenv("ANS_REAL_PLANTS");
  const std::string chosen = "," + std::string(pick && *pick ? pick : "odometry_turn_gain,null") + ",";
  int right = 0, runs = 0;
  for (const Plant& plant : plants()) {
    if (chosen != ",all," && chosen.find("," + plant.name + ",") == std::string::npos) continue;
    for (int s = 0; s < seeds; ++s) {
      const Diagnosis d = diagnose_planted(plant, 11 + static_cast<uint32_t>(s), max_rungs);
      ++runs;
      bool named = plant.truth.channel.empty(), decoy = false;
      std::string got;
      for (const motion::Effect* e : rungs(d)) {
        const Claim c = claim_of(*e);
        got += c.text() + "; ";
        if (!plant.truth.channel.empty()) named |= matches(c, plant.truth);
        for (const auto& col : kDrawnColumns) decoy |= c.covariate == col && col != plant.truth.covariate;
      }
      right += named && !decoy;
      EXPECT_TRUE(named) << plant.name << " seed " << s << ": " << got;
      EXPECT_FALSE(decoy) << plant.name << " seed " << s << ": a decoy in " << got;
      for (size_t r = 1; r < d.ladder.size(); ++r)
        EXPECT_LT(d.ladder[r].heldout_nll_per_step, d.ladder[r - 1].heldout_nll_per_step) << plant.name << " rung " << r;
      if (table) {
        std::printf("| %s | %d | %s | %s |\n", plant.name.c_str(), s, got.c_str(), named && !decoy ? "right" : "WRONG");
        print_ladder(d);
      }
    }
  }
  std::printf("real logs, planted causes named right: %d / %d\n", right, runs);
}
