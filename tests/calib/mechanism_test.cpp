#include "tests/calib/mechanism.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>

#include "common/geometry.h"

using namespace ans;
using namespace ans::calib;
using namespace ans::calib::mech;
using motion::Action;

namespace {

struct Data {
  MeasurementLog log;
  std::vector<Step> steps;
};

Data make(std::vector<Mechanism> hidden, uint64_t seed = 1, int episodes = 60, int steps = 100) {
  Scenario s;
  s.hidden = std::move(hidden);
  s.seed = seed;
  s.episodes = episodes;
  s.steps_per_episode = steps;
  Data d{generate(Robot{}, s), {}};
  d.steps = make_steps(d.log);
  return d;
}

double num(const MeasurementLog& log, const Step& s, const char* column) {
  return log.numeric_row(static_cast<size_t>(s.row))[log.schema.numeric_index(column)];
}
std::string level(const MeasurementLog& log, const Step& s, const char* column) {
  const int c = log.schema.categorical_index(column);
  return log.schema.categorical[static_cast<size_t>(c)].levels[static_cast<size_t>(log.codes_row(static_cast<size_t>(s.row))[c])];
}
Pose2 odom_error(const Step& s) { return {s.o.x - s.u.x, s.o.y - s.u.y, wrap_angle(s.o.theta - s.u.theta)}; }
bool is_turn(Action a) { return a == Action::TurnLeft || a == Action::TurnRight; }
bool reversal(const Step& s) { return is_turn(s.action) && is_turn(s.previous) && s.action != s.previous; }

struct Stats {
  double mean = 0.0, sd = 0.0;
  size_t n = 0;
};
Stats stats(const std::vector<double>& v) {
  Stats s;
  s.n = v.size();
  for (double x : v) s.mean += x / static_cast<double>(v.size());
  for (double x : v) s.sd += (x - s.mean) * (x - s.mean) / static_cast<double>(v.size() - 1);
  s.sd = std::sqrt(s.sd);
  return s;
}
// Values of f over the steps where keep holds.
std::vector<double> values(const std::vector<Step>& steps, const std::function<bool(const Step&)>& keep,
                           const std::function<double(const Step&)>& f) {
  std::vector<double> out;
  for (const Step& s : steps)
    if (keep(s)) out.push_back(f(s));
  return out;
}
Stats stats_of(const std::vector<Step>& steps, const std::function<bool(const Step&)>& keep,
               const std::function<double(const Step&)>& f) {
  return stats(values(steps, keep, f));
}
// Least-squares slope and the fitted value at x0.
std::pair<double, double> line(const std::vector<double>& x, const std::vector<double>& y, double x0) {
  const double mx = stats(x).mean, my = stats(y).mean;
  double sxy = 0.0, sxx = 0.0;
  for (size_t i = 0; i < x.size(); ++i) {
    sxy += (x[i] - mx) * (y[i] - my);
    sxx += (x[i] - mx) * (x[i] - mx);
  }
  const double b = sxy / sxx;
  return {b, my + b * (x0 - mx)};
}
const auto kForward = [](const Step& s) { return s.action == Action::Forward; };
const auto kUx = [](const Step& s) { return s.u.x; };
const auto kOx = [](const Step& s) { return s.o.x; };
double max_abs_difference(const std::vector<Step>& a, const std::vector<Step>& b, bool odometry) {
  double m = 0.0;
  for (size_t i = 0; i < a.size(); ++i) {
    const Pose2 &p = odometry ? a[i].o : a[i].u, &q = odometry ? b[i].o : b[i].u;
    m = std::max({m, std::abs(p.x - q.x), std::abs(p.y - q.y), std::abs(wrap_angle(p.theta - q.theta))});
  }
  return m;
}

}  // namespace

TEST(Mechanism, NullRobotOdometryFollowsTruthWithinBaseNoise) {
  const Data d = make({});
  ASSERT_EQ(d.steps.size(), 6000u);
  const auto all = [](const Step&) { return true; };
  const Stats ex = stats_of(d.steps, all, [](const Step& s) { return odom_error(s).x; });
  const Stats ey = stats_of(d.steps, all, [](const Step& s) { return odom_error(s).y; });
  const Stats et = stats_of(d.steps, all, [](const Step& s) { return odom_error(s).theta; });
  const Stats fx = stats_of(d.steps, kForward, kUx);
  const Stats ft = stats_of(d.steps, kForward, [](const Step& s) { return s.u.theta; });
  const Stats tt = stats_of(d.steps, [](const Step& s) { return s.action == Action::TurnLeft; },
                            [](const Step& s) { return s.u.theta; });
  std::printf("base noise: forward x sd %.2f mm, forward theta sd %.3f deg, turn theta sd %.3f deg; odometry error sd "
              "x %.2f mm, y %.2f mm, theta %.3f deg\n", fx.sd * 1e3, rad2deg(ft.sd), rad2deg(tt.sd), ex.sd * 1e3,
              ey.sd * 1e3, rad2deg(et.sd));
  for (const Stats& e : {ex, ey, et}) EXPECT_LT(std::abs(e.mean), 4.0 * e.sd / std::sqrt(static_cast<double>(e.n)));
  EXPECT_GT(ex.sd, 0.0005);
  EXPECT_LT(ex.sd, 0.003);
  EXPECT_LT(ey.sd, 0.003);
  EXPECT_GT(rad2deg(et.sd), 0.05);
  EXPECT_LT(rad2deg(et.sd), 0.3);
}

TEST(Mechanism, NullRobotMovesLikeLocobot) {
  const Data d = make({});
  const Stats fx = stats_of(d.steps, kForward, kUx);
  const Stats fy = stats_of(d.steps, kForward, [](const Step& s) { return s.u.y; });
  EXPECT_NEAR(fx.mean, 0.25, 0.001);
  EXPECT_NEAR(fy.mean, 0.0, 0.001);
  EXPECT_GT(fx.sd, 0.002);
  EXPECT_LT(fx.sd, 0.006);
  for (Action a : {Action::TurnLeft, Action::TurnRight}) {
    const double sign = a == Action::TurnLeft ? 1.0 : -1.0;
    const Stats t = stats_of(d.steps, [a](const Step& s) { return s.action == a; },
                             [](const Step& s) { return rad2deg(s.u.theta); });
    EXPECT_NEAR(t.mean, 10.0 * sign, 0.1);
    EXPECT_GT(t.sd, 0.3);
    EXPECT_LT(t.sd, 0.8);
    EXPECT_LT(std::abs(stats_of(d.steps, [a](const Step& s) { return s.action == a; }, kUx).mean), 0.001);
  }
}

TEST(Mechanism, ActionsMixForwardTurnsAndFrequentReversals) {
  const Data d = make({});
  const double n = static_cast<double>(d.steps.size());
  const double forward = static_cast<double>(values(d.steps, kForward, kUx).size()) / n;
  const auto turns = values(d.steps, [](const Step& s) { return is_turn(s.action); }, kUx);
  const auto reversals = values(d.steps, reversal, kUx);
  EXPECT_GT(forward, 0.4);
  EXPECT_LT(forward, 0.6);
  EXPECT_GT(static_cast<double>(reversals.size()), 0.1 * static_cast<double>(turns.size()));
}

TEST(Mechanism, CovariatesHaveTheDocumentedColumnsAndCorrelations) {
  const Data d = make({});
  const MeasurementLog& log = d.log;
  EXPECT_EQ(log.schema.numeric,
            (std::vector<std::string>{"battery_v", "payload_kg", "temperature_c", "humidity", "motor_current_a"}));
  ASSERT_EQ(log.schema.categorical.size(), 4u);
  EXPECT_EQ(log.schema.categorical[0].name, "floor");
  EXPECT_EQ(log.covariate_order.size(), 9u);
  ASSERT_EQ(log.numeric.size(), log.rows.size() * 5);
  ASSERT_EQ(log.codes.size(), log.rows.size() * 4);
  for (size_t r = 0; r < log.rows.size(); ++r)
    for (size_t c = 0; c < 4; ++c) {
      ASSERT_GE(log.codes_row(r)[c], 0);
      ASSERT_LT(static_cast<size_t>(log.codes_row(r)[c]), log.schema.categorical[c].levels.size());
    }
  std::vector<double> first_v, last_v;
  int floor_changes = 0;
  for (const LogEpisode& ep : log.episodes) {
    const size_t a = static_cast<size_t>(ep.first_row), b = a + static_cast<size_t>(ep.num_rows) - 1;
    first_v.push_back(log.numeric_row(a)[0]);
    last_v.push_back(log.numeric_row(b)[0]);
    for (size_t r = a + 1; r <= b; ++r) {
      EXPECT_EQ(log.numeric_row(r)[1], log.numeric_row(a)[1]);  // payload: per episode
      floor_changes += log.codes_row(r)[0] != log.codes_row(r - 1)[0];
    }
  }
  EXPECT_NEAR(stats(first_v).mean, 12.6, 0.1);
  EXPECT_NEAR(stats(last_v).mean, 11.4, 0.15);
  const double steps_per_floor_change = static_cast<double>(d.steps.size()) / floor_changes;
  EXPECT_GT(steps_per_floor_change, 20.0);
  EXPECT_LT(steps_per_floor_change, 45.0);
  const auto all = [](const Step&) { return true; };
  const auto v = values(d.steps, all, [&](const Step& s) { return num(log, s, "battery_v"); });
  const auto i = values(d.steps, all, [&](const Step& s) { return num(log, s, "motor_current_a"); });
  const double rho = line(v, i, 0.0).first * stats(v).sd / stats(i).sd;
  EXPECT_GT(rho, 0.45);
  EXPECT_LT(rho, 0.75);
}

TEST(Mechanism, SurfaceSlipShortensTrueForwardOnCarpetButNotOdometry) {
  const Data d = make({Mechanism::SurfaceSlip}), null = make({});
  const auto carpet = [&](const Step& s) { return kForward(s) && level(d.log, s, "floor") == "carpet"; };
  const auto other = [&](const Step& s) { return kForward(s) && level(d.log, s, "floor") != "carpet"; };
  EXPECT_NEAR(stats_of(d.steps, carpet, kUx).mean / stats_of(d.steps, other, kUx).mean, 0.97, 0.004);
  EXPECT_NEAR(stats_of(d.steps, carpet, kOx).mean / stats_of(d.steps, other, kOx).mean, 1.0, 0.004);
  EXPECT_NEAR(stats_of(d.steps, carpet, kOx).mean, 0.25, 0.001);
  EXPECT_LT(max_abs_difference(d.steps, null.steps, true), 1e-9);  // the encoders never see it
}

TEST(Mechanism, BacklashLosesHeadingOnTurnReversalsUnseenByOdometry) {
  const auto loss_deg = [](const Data& d, bool odometry) {
    const auto mag = [odometry](const Step& s) { return rad2deg(std::abs(odometry ? s.o.theta : s.u.theta)); };
    const auto repeat = [](const Step& s) { return is_turn(s.action) && s.action == s.previous; };
    return stats_of(d.steps, repeat, mag).mean - stats_of(d.steps, reversal, mag).mean;
  };
  const Data d = make({Mechanism::Backlash}), null = make({});
  EXPECT_NEAR(loss_deg(d, false), 0.8, 0.15);
  EXPECT_NEAR(loss_deg(d, true), 0.0, 0.1);
  EXPECT_NEAR(loss_deg(null, false), 0.0, 0.1);
  // Forward after a left turn reverses the left wheel, which lags: the robot veers left (~0.4 deg).
  const auto after_left = [](const Step& s) { return kForward(s) && s.previous == Action::TurnLeft; };
  EXPECT_NEAR(rad2deg(stats_of(d.steps, after_left, [](const Step& s) { return s.u.theta; }).mean), 0.4, 0.1);
  EXPECT_NEAR(rad2deg(stats_of(d.steps, after_left, [](const Step& s) { return s.o.theta; }).mean), 0.0, 0.05);
}

TEST(Mechanism, BatteryGainScalesTrueAndOdometryForwardWithVoltage) {
  const Data d = make({Mechanism::BatteryGain});
  const auto v = values(d.steps, kForward, [&](const Step& s) { return num(d.log, s, "battery_v"); });
  const auto [true_slope, true_at_mean] = line(v, values(d.steps, kForward, kUx), 12.0);
  const auto [odom_slope, odom_at_mean] = line(v, values(d.steps, kForward, kOx), 12.0);
  EXPECT_NEAR(true_slope, 0.25 * 0.04, 0.002);
  EXPECT_NEAR(true_at_mean, 0.25 * 0.97, 0.001);
  EXPECT_NEAR(odom_slope, true_slope, 0.001);
  EXPECT_NEAR(odom_at_mean, true_at_mean, 0.0005);
}

TEST(Mechanism, BatterySaturationIsAHingeAtTheKnee) {
  const Data d = make({Mechanism::BatterySaturation});
  const auto high = [&](const Step& s) { return kForward(s) && num(d.log, s, "battery_v") > 12.1; };
  const auto low = [&](const Step& s) { return kForward(s) && num(d.log, s, "battery_v") < 11.7; };
  const Stats lv = stats_of(d.steps, low, [&](const Step& s) { return num(d.log, s, "battery_v"); });
  EXPECT_NEAR(stats_of(d.steps, high, kUx).mean, 0.25, 0.0008);
  EXPECT_NEAR(stats_of(d.steps, low, kUx).mean, 0.25 * (1.0 - 0.06 * (12.0 - lv.mean)), 0.0015);
}

TEST(Mechanism, GyroDriftRandomWalksOdometryHeadingOnly) {
  const Data d = make({Mechanism::GyroDrift}), null = make({});
  const auto step_of = [&](const Step& s) { return d.log.rows[static_cast<size_t>(s.row)].step; };
  const auto err = [](const Step& s) { return odom_error(s).theta; };
  const Stats early = stats_of(d.steps, [&](const Step& s) { return step_of(s) <= 20; }, err);
  const Stats last = stats_of(d.steps, [&](const Step& s) { return step_of(s) > 80; }, err);
  EXPECT_GT(last.sd * last.sd, 3.0 * early.sd * early.sd);
  EXPECT_LT(max_abs_difference(d.steps, null.steps, false), 1e-12);  // truth is untouched
}

TEST(Mechanism, WheelAsymmetryCurvesForwardStepsWhileOdometrySaysStraight) {
  const Data d = make({Mechanism::WheelAsymmetry}), null = make({});
  const auto theta_deg = [](const Step& s) { return rad2deg(s.u.theta); };
  EXPECT_NEAR(stats_of(d.steps, kForward, theta_deg).mean, rad2deg(0.25 * 0.005 / 0.235), 0.05);
  EXPECT_NEAR(rad2deg(stats_of(d.steps, kForward, [](const Step& s) { return s.o.theta; }).mean), 0.0, 0.03);
  int curved = 0, forward = 0;
  for (size_t i = 0; i < d.steps.size(); ++i)
    if (kForward(d.steps[i])) {
      ++forward;
      curved += d.steps[i].u.theta > null.steps[i].u.theta;
    }
  EXPECT_GT(curved, 0.99 * forward);  // consistently, not on average
}

TEST(Mechanism, LatencyCarriesThePreviousTurnIntoTheNextStepSeenByOdometry) {
  const Data d = make({Mechanism::Latency});
  const auto after_left = [](const Step& s) { return kForward(s) && s.previous == Action::TurnLeft; };
  const auto after_forward = [](const Step& s) { return kForward(s) && s.previous == Action::Forward; };
  const double theta_deg = rad2deg(stats_of(d.steps, after_left, [](const Step& s) { return s.u.theta; }).mean);
  EXPECT_GT(theta_deg, 0.2);
  EXPECT_LT(theta_deg, 0.6);
  EXPECT_LT(stats_of(d.steps, after_left, kUx).mean, 0.245);
  EXPECT_NEAR(stats_of(d.steps, after_forward, kUx).mean, 0.25, 0.001);
  EXPECT_NEAR(rad2deg(stats_of(d.steps, after_left, [](const Step& s) { return odom_error(s).theta; }).mean), 0.0, 0.05);
}

TEST(Mechanism, CollisionBlocksTheBaseWhileTheWheelsTurn) {
  const Data d = make({Mechanism::Collision}), null = make({});
  const auto hit = [&](const Step& s) { return kForward(s) && d.log.rows[static_cast<size_t>(s.row)].collided; };
  EXPECT_NEAR(stats_of(d.steps, hit, kUx).mean, 0.25 * 0.55, 0.02);
  EXPECT_NEAR(stats_of(d.steps, hit, kOx).mean, 0.25, 0.001);
  EXPECT_NEAR(stats_of(null.steps, hit, kUx).mean, 0.25, 0.001);  // the flag alone does nothing
  const double share = static_cast<double>(values(d.steps, hit, kUx).size()) / values(d.steps, kForward, kUx).size();
  EXPECT_NEAR(share, 0.15, 0.03);
}

TEST(Mechanism, OdometryOnlyMechanismsLeaveTruthUntouched) {
  const Data null = make({});
  const Data radius = make({Mechanism::WrongWheelRadius}), track = make({Mechanism::WrongTrackWidth});
  const Data glitch = make({Mechanism::EncoderGlitch});
  for (const Data* d : {&radius, &track, &glitch}) EXPECT_LT(max_abs_difference(d->steps, null.steps, false), 1e-12);
  EXPECT_NEAR(stats_of(radius.steps, kForward, kOx).mean / stats_of(radius.steps, kForward, kUx).mean, 1.01, 0.002);
  const auto left = [](const Step& s) { return s.action == Action::TurnLeft; };
  EXPECT_NEAR(stats_of(track.steps, left, [](const Step& s) { return s.o.theta / s.u.theta; }).mean, 1.0 / 1.02, 0.003);
  const auto err_theta = [](const Step& s) { return odom_error(s).theta; };
  const auto on_tile = [&](const Step& s) { return level(glitch.log, s, "floor") == "tile"; };
  const double tile = stats_of(glitch.steps, on_tile, err_theta).sd;
  const double rest = stats_of(glitch.steps, [&](const Step& s) { return !on_tile(s); }, err_theta).sd;
  EXPECT_GT(tile, 1.5 * rest);
}

TEST(Mechanism, CovariateMechanismsFollowTheirColumn) {
  const auto fwd_theta = [](const Step& s) { return s.u.theta; };
  const Data pull = make({Mechanism::PayloadPull});
  const auto kg = values(pull.steps, kForward, [&](const Step& s) { return num(pull.log, s, "payload_kg"); });
  EXPECT_NEAR(rad2deg(line(kg, values(pull.steps, kForward, fwd_theta), 0.0).first), -0.2, 0.05);
  const Data thr = make({Mechanism::ThresholdSlip});
  const auto heavy = [&](const Step& s) { return kForward(s) && num(thr.log, s, "payload_kg") > 2.0; };
  const auto light = [&](const Step& s) { return kForward(s) && num(thr.log, s, "payload_kg") <= 2.0; };
  EXPECT_NEAR(stats_of(thr.steps, heavy, kUx).mean / stats_of(thr.steps, light, kUx).mean, 0.97, 0.004);
  const Data temp = make({Mechanism::TemperatureRadius});
  const auto c = values(temp.steps, kForward, [&](const Step& s) { return num(temp.log, s, "temperature_c"); });
  EXPECT_NEAR(line(c, values(temp.steps, kForward, kUx), 0.0).first, 0.25 * 0.003, 0.00025);
}

TEST(Mechanism, FloorSlopeDriftsDownhillInTheWorldFrame) {
  const Data d = make({Mechanism::FloorSlope});
  // Turns in place: what moves the base is the slope, in a fixed world direction whatever the heading.
  const auto turn = [](const Step& s) { return is_turn(s.action); };
  const auto world_dx = [](const Step& s) { return std::cos(s.heading_rad) * s.u.x - std::sin(s.heading_rad) * s.u.y; };
  const auto world_dy = [](const Step& s) { return std::sin(s.heading_rad) * s.u.x + std::cos(s.heading_rad) * s.u.y; };
  EXPECT_NEAR(stats_of(d.steps, turn, world_dx).mean, 0.0025 * std::cos(deg2rad(30.0)), 0.0003);
  EXPECT_NEAR(stats_of(d.steps, turn, world_dy).mean, 0.0025 * std::sin(deg2rad(30.0)), 0.0003);
}

TEST(Mechanism, FloorMechanismsAddNoiseOrModesOnTheirFloor) {
  const auto tile = [](const Data& d) { return [&d](const Step& s) { return level(d.log, s, "floor") == "tile"; }; };
  const auto theta = [](const Step& s) { return s.u.theta; };
  const auto left = [](const Step& s) { return s.action == Action::TurnLeft; };
  const Data jitter = make({Mechanism::SurfaceSlipJitter}), null = make({});
  const auto on_tile = tile(jitter);
  const auto left_tile = [&](const Step& s) { return left(s) && on_tile(s); };
  EXPECT_GT(stats_of(jitter.steps, left_tile, theta).sd, 1.2 * stats_of(null.steps, left_tile, theta).sd);
  // Bumps: a second mode on wood, so large deviations from the null robot's step appear there only.
  const Data bumps = make({Mechanism::Bumps});
  int wood = 0, wood_big = 0, rest_big = 0;
  for (size_t i = 0; i < bumps.steps.size(); ++i) {
    const bool on_wood = level(bumps.log, bumps.steps[i], "floor") == "wood";
    const bool big = std::abs(wrap_angle(bumps.steps[i].u.theta - null.steps[i].u.theta)) > deg2rad(0.5);
    wood += on_wood;
    (on_wood ? wood_big : rest_big) += big;
  }
  EXPECT_EQ(rest_big, 0);
  EXPECT_NEAR(static_cast<double>(wood_big) / wood, 0.1 * 0.74, 0.03);  // P(|N(0, 1.5 deg)| > 0.5 deg) = 0.74
}

TEST(Mechanism, EveryMechanismChangesTheLogAndHasATruthLabel) {
  const Data null = make({}, 3, 10, 60);
  for (Mechanism m : all_mechanisms()) {
    SCOPED_TRACE(std::string(name(m)));
    EXPECT_EQ(parse_mechanism(name(m)), m);
    const Data d = make({m}, 3, 10, 60);
    EXPECT_GT(std::max(max_abs_difference(d.steps, null.steps, false), max_abs_difference(d.steps, null.steps, true)), 1e-6);
    const auto labels = truth(m);
    ASSERT_FALSE(labels.empty());
    for (const Truth& t : labels) {
      EXPECT_TRUE(t.channel == "seen" || t.channel == "unseen" || t.channel == "odometry");
      EXPECT_TRUE(t.form == "offset" || t.form == "scale" || t.form == "noise" || t.form == "mode" || t.form == "drift");
      EXPECT_FALSE(t.actions.empty());
      const bool column = d.log.schema.numeric_index(t.covariate) >= 0 || d.log.schema.categorical_index(t.covariate) >= 0;
      EXPECT_TRUE(column || t.covariate == "previous_action" || t.covariate == "action_x_previous" ||
                  t.covariate == "heading" || t.covariate == "time" || t.covariate == "collided" || t.covariate == "none");
    }
  }
  EXPECT_TRUE(truth(Mechanism::Null).empty());
  // Strength 0 turns every mechanism off (the gyro still replaces the wheel heading, so it is left out).
  std::vector<Mechanism> all_but_gyro;
  for (Mechanism m : all_mechanisms())
    if (m != Mechanism::GyroDrift) all_but_gyro.push_back(m);
  Scenario zero{all_but_gyro, 10, 60, 3, 0.0, {}};
  const auto zero_steps = make_steps(generate(Robot{}, zero));
  EXPECT_LT(max_abs_difference(zero_steps, null.steps, false), 1e-12);
  EXPECT_LT(max_abs_difference(zero_steps, null.steps, true), 1e-12);
  // A compound differs from each of its parts.
  const Data both = make({Mechanism::Backlash, Mechanism::BatteryGain, Mechanism::FloorSlope}, 3, 10, 60);
  for (Mechanism m : {Mechanism::Backlash, Mechanism::BatteryGain, Mechanism::FloorSlope})
    EXPECT_GT(max_abs_difference(both.steps, make({m}, 3, 10, 60).steps, false), 1e-6);
}

TEST(Mechanism, SameSeedSameLogDifferentSeedDiffers) {
  const Data a = make({Mechanism::Bumps, Mechanism::Latency}, 5, 5, 50);
  const Data b = make({Mechanism::Bumps, Mechanism::Latency}, 5, 5, 50);
  const Data c = make({Mechanism::Bumps, Mechanism::Latency}, 6, 5, 50);
  EXPECT_EQ(max_abs_difference(a.steps, b.steps, false), 0.0);
  EXPECT_EQ(max_abs_difference(a.steps, b.steps, true), 0.0);
  EXPECT_EQ(a.log.numeric, b.log.numeric);
  EXPECT_EQ(a.log.codes, b.log.codes);
  EXPECT_GT(max_abs_difference(a.steps, c.steps, false), 1e-4);
  EXPECT_NE(a.log.numeric, c.log.numeric);
}

TEST(Mechanism, RoundTripsThroughWriteAndReadLogs) {
  const Data d = make({Mechanism::SurfaceSlip, Mechanism::Collision}, 2, 4, 40);
  const auto path = (std::filesystem::temp_directory_path() / "ans_mechanism_test_roundtrip.csv").string();
  write_log(path, d.log);
  const MeasurementLog r = read_logs({path}, false);
  ASSERT_EQ(r.rows.size(), d.log.rows.size());
  ASSERT_EQ(r.episodes.size(), d.log.episodes.size());
  EXPECT_TRUE(r.has_t && r.has_collided);
  EXPECT_EQ(r.schema.numeric, d.log.schema.numeric);
  EXPECT_EQ(r.covariate_order, d.log.covariate_order);
  for (size_t i = 0; i < r.rows.size(); ++i) {
    const LogRow &a = r.rows[i], &b = d.log.rows[i];
    ASSERT_EQ(a.action, b.action);
    ASSERT_EQ(a.step, b.step);
    ASSERT_EQ(a.collided, b.collided);
    EXPECT_NEAR(a.T_world_robot.x, b.T_world_robot.x, 1e-8);
    EXPECT_NEAR(a.T_world_robot.theta, b.T_world_robot.theta, 1e-8);
    EXPECT_NEAR(a.T_odom_robot.y, b.T_odom_robot.y, 1e-8);
    EXPECT_NEAR(a.t, b.t, 1e-9);
    for (size_t c = 0; c < r.schema.numeric.size(); ++c) EXPECT_NEAR(r.numeric_row(i)[c], d.log.numeric_row(i)[c], 1e-8);
    for (const char* col : {"floor", "zone", "lights", "operator"}) {
      const int ci = r.schema.categorical_index(col), cj = d.log.schema.categorical_index(col);
      ASSERT_GE(ci, 0);
      EXPECT_EQ(r.schema.categorical[static_cast<size_t>(ci)].levels[static_cast<size_t>(r.codes_row(i)[ci])],
                d.log.schema.categorical[static_cast<size_t>(cj)].levels[static_cast<size_t>(d.log.codes_row(i)[cj])]);
    }
  }
  std::filesystem::remove(path);
}
