#pragma once
// Causes planted in the motion of a real robot's log (its truth and odometry re-integrated from changed
// increments), with per-episode columns drawn so that each plant has a covariate and the rest are decoys: shared by
// the real-log tests (MRCLAM: commands as odometry; OptiOdom: wheel encoders).
#include <gtest/gtest.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "calib/base_fit.h"
#include "calib/diagnose.h"
#include "common/files.h"
#include "common/geometry.h"
#include "tests/calib/claims.h"
#include "tests/calib/mechanism.h"
#include "tests/support/scratch.h"

namespace ans::calib::planted {

inline std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::istringstream in(line);
  for (std::string cell; std::getline(in, cell, ',');) out.push_back(cell);
  return out;
}

// Columns drawn per episode of a real log, so that a planted cause has a covariate and the others are decoys.
struct EpisodeColumns {
  std::string floor, zone;  // tile / carpet; a / b / c
  double payload_kg = 0, battery_v = 12, humidity = 50;
};

// A cause planted in the real motion: it changes the window's truth increment `u` and, when the encoders would see
// it, the odometry increment `v` (MRCLAM: the commands integrated; OptiOdom: the wheel encoders) of one step;
// `truth` is what diagnose should name.
struct Plant {
  std::string name;
  mech::Truth truth;
  std::function<void(const EpisodeColumns&, const std::string& action, Pose2& u, Pose2& v)> apply;
};

inline std::vector<Plant> plants() {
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

inline const std::vector<std::string> kDrawnColumns = {"floor", "zone", "payload_kg", "battery_v", "humidity"};

// A real log (`path`: the first nine columns episode, step, action, truth and odometry poses) with the drawn
// columns and `plant` applied: the truth and the odometry re-integrated from their changed increments.
inline std::string with_plant(const Plant& plant, uint32_t seed, const std::string& path) {
  std::istringstream in(read_text_or_gz_file(path));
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

// The effects the ladder added, first rung first.
inline std::vector<const motion::Effect*> rungs(const Diagnosis& d) {
  std::vector<const motion::Effect*> out;
  for (size_t k = d.fitted.effects.size() - (d.ladder.size() - 1); k < d.fitted.effects.size(); ++k)
    out.push_back(&d.fitted.effects[k]);
  return out;
}

// Every third episode held out.
inline std::vector<bool> every_third(const MeasurementLog& log) {
  std::vector<bool> held(log.episodes.size());
  for (size_t e = 0; e < held.size(); ++e) held[e] = e % 3 == 0;
  return held;
}

inline void print_ladder(const Diagnosis& d) {
  for (const auto& r : d.ladder)
    std::printf("  %-70s dBIC %9.1f  held-out NLL/step %.4f  drift@50 %.3f m\n", r.added.empty() ? "(base)" : r.added.c_str(),
                r.delta_bic, r.heldout_nll_per_step, r.drift50_m);
}

// Whether `plant` is among the comma-separated names in the environment variable `var` ("all": every plant).
inline bool chosen(const char* var, const std::string& fallback, const Plant& plant) {
  const char* pick = std::getenv(var);
  const std::string names = pick && *pick ? pick : fallback;
  if (names == "all") return true;
  std::istringstream in(names);
  for (std::string name; std::getline(in, name, ',');)
    if (name == plant.name) return true;
  return false;
}

// The base a user would build from a real log: `fit --refit-base` from the ideal model, every episode.
inline motion::MotionModel refit_base_of(const std::string& path) {
  const MeasurementLog log = read_logs({path}, false);
  BaseFitOptions opt;
  opt.max_components = 2;  // keeps the tests quick (4 by default: the same findings, ~3x the time)
  return refit_base(motion::MotionModel::builtin("ideal"), make_step_set(log, std::vector<bool>(log.episodes.size(), true)),
                    opt)
      .model;
}

// ANS_REAL_KEEP=<folder>: the planted log split as the tests split it and the base, for `ans calib diagnose
// --model <stem>_base.json --log <stem>_train.csv --heldout <stem>_heldout.csv`.
inline void keep_for_the_cli(const std::string& name, const std::string& text, const motion::MotionModel& base) {
  const char* dir = std::getenv("ANS_REAL_KEEP");
  if (!dir || !*dir) return;
  const std::string stem = std::string(dir) + "/" + name;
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
  base.save(stem + "_base.json");
}

// `plant` in the real log at `path` (columns drawn with `seed`), diagnosed against `base` with every third episode
// held out.
inline Diagnosis diagnose_planted(const Plant& plant, uint32_t seed, int max_effects, const std::string& path,
                                  const motion::MotionModel& base) {
  std::string stem = path.substr(path.find_last_of('/') + 1);
  stem = stem.substr(0, stem.find('.')) + "_" + plant.name + "_" + std::to_string(seed);
  const std::string text = with_plant(plant, seed, path);
  keep_for_the_cli(stem, text, base);
  const auto file = ans::testing::scratch_path(stem + ".csv");
  write_text_file(file, text);
  const MeasurementLog log = read_logs({file.string()}, false);
  DiagnoseOptions opt;
  opt.max_effects = max_effects;
  return diagnose(base, log, every_third(log), opt);
}

// Named right: a rung claims the plant's channel, covariate and form (any rung for the null plant); a decoy: a rung
// depends on a drawn column that is not the plant's. `got` lists the rungs' claims.
struct Verdict {
  bool named = false, decoy = false;
  std::string got;
};

inline Verdict judge(const Plant& plant, const Diagnosis& d) {
  Verdict v;
  v.named = plant.truth.channel.empty();
  for (const motion::Effect* e : rungs(d)) {
    const Claim c = claim_of(*e);
    v.got += c.text() + "; ";
    if (!plant.truth.channel.empty()) v.named |= matches(c, plant.truth);
    for (const auto& col : kDrawnColumns) v.decoy |= c.covariate == col && col != plant.truth.covariate;
  }
  return v;
}

// Expects `plant` named right without a decoy and every rung to lower the held-out NLL; `table`: prints the row
// and the ladder. 1 when named right.
inline int expect_named_right(const Plant& plant, int seed, const Diagnosis& d, bool table) {
  const auto [named, decoy, got] = judge(plant, d);
  EXPECT_TRUE(named) << plant.name << " seed " << seed << ": " << got;
  EXPECT_FALSE(decoy) << plant.name << " seed " << seed << ": a decoy in " << got;
  for (size_t r = 1; r < d.ladder.size(); ++r)
    EXPECT_LT(d.ladder[r].heldout_nll_per_step, d.ladder[r - 1].heldout_nll_per_step) << plant.name << " rung " << r;
  if (table) {
    std::printf("| %s | %d | %s | %s |\n", plant.name.c_str(), seed, got.c_str(), named && !decoy ? "right" : "WRONG");
    print_ladder(d);
  }
  return named && !decoy;
}

}  // namespace ans::calib::planted
