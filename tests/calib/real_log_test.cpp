// `diagnose` on logs of real robots that none of our generators made: five iRobot Creates of the UTIAS MRCLAM
// dataset with Vicon truth and their commanded velocities as the odometry (tests/calib/data/mrclam). The base is
// refitted from one run (dataset 6), the diagnosis runs on another (dataset 7), as a user would calibrate.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <sstream>

#include "calib/base_fit.h"
#include "calib/diagnose.h"
#include "common/files.h"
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

// Dataset 7 with two columns per episode, `floor` (tile / carpet) and the decoy `zone` (a / b / c), and a slip
// planted on carpet: the base travels `slip` less on forward steps than it did, the commands unchanged (unseen).
std::string with_planted_slip(double slip, uint32_t seed) {
  std::istringstream in(read_text_or_gz_file(fixture("mrclam7.csv.gz")));
  std::ostringstream out;
  std::mt19937 rng(seed);
  std::string line, episode, floor, zone;
  Pose2 truth_before, planted;
  bool header = true;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    if (header) {
      out << line << ",floor,zone\n";
      header = false;
      continue;
    }
    auto c = split(line);
    const Pose2 truth{std::stod(c[3]), std::stod(c[4]), std::stod(c[5])};
    if (c[0] != episode) {
      episode = c[0];
      floor = rng() % 2 ? "carpet" : "tile";
      zone = std::string(1, static_cast<char>('a' + rng() % 3));
      planted = truth;
    } else {
      Pose2 u = truth_before.between(truth);
      if (floor == "carpet" && c[2] == "forward") u.x *= 1.0 - slip;
      planted = planted * u;
    }
    truth_before = truth;
    std::ostringstream pose;
    pose.precision(9);
    pose << planted.x << "," << planted.y << "," << planted.theta;
    out << c[0] << "," << c[1] << "," << c[2] << "," << pose.str();
    for (size_t k = 6; k < c.size(); ++k) out << "," << c[k];
    out << "," << floor << "," << zone << "\n";
  }
  return out.str();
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

TEST(RealLogs, ASlipPlantedInRealMotionIsNamedOnItsFloorAndTheDecoyIsNot) {
  const auto path = ans::testing::scratch_path("mrclam7_planted.csv");
  write_text_file(path, with_planted_slip(0.1, 7));
  const MeasurementLog log = read_logs({path.string()}, false);
  DiagnoseOptions opt;
  opt.max_effects = 1;  // the second rung is the real reversal lag (the test above); one keeps CI short
  const Diagnosis d = diagnose(base_from_dataset6(), log, every_third(log), opt);
  ASSERT_TRUE(d.missing_effect_found) << d.conclusion;
  bool floor = false;
  std::string ladder;
  for (size_t k = d.fitted.effects.size() - (d.ladder.size() - 1); k < d.fitted.effects.size(); ++k) {
    const motion::Effect& e = d.fitted.effects[k];
    ladder += e.label() + "; ";
    EXPECT_NE(e.depends_on, "zone") << ladder;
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
