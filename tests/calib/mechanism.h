#pragma once
// Mechanism-level test logs for calib/: a simulated LoCoBot-like differential-drive robot whose measurement logs
// come from wheel, gear, encoder and ground physics integrated in substeps, never from the motion-model effects,
// so `ans calib diagnose` can be scored on causes it was not built from. Each hidden mechanism is a physical cause
// with a truth label (how it should show up in a log) for a confusion table.
//
//   auto log = mech::generate(mech::Robot{}, {.hidden = {mech::Mechanism::Backlash}, .seed = 7});
//
// Random streams are split so that logs with the same seed share actions, covariates, start poses, collision
// flags and base noise whatever mechanisms are on: a mechanism's effect can be read off paired steps.
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "calib/log.h"

namespace ans::calib::mech {

// The robot's hardware and base (always-on) noise. The controller is open-loop in time: each action runs a
// trapezoidal motor-speed profile for step_duration_s, sized with the controller's radius/track; the encoders sit
// on the motors; the odometry integrates quantised counts with its nominal radius/track.
struct Robot {
  double wheel_radius_left_m = 0.0352, wheel_radius_right_m = 0.0352;  // actual, at reference_temperature_c
  double track_width_m = 0.235;                                        // actual
  double controller_wheel_radius_m = 0.0352, controller_track_width_m = 0.235;
  double nominal_wheel_radius_m = 0.0352, nominal_track_width_m = 0.235;  // the odometry's belief
  int encoder_counts_per_rev = 2000;
  double forward_m = 0.25, turn_deg = 10.0;
  double step_duration_s = 1.0;  // one action; rows are this far apart in t
  int substeps = 50;
  double ramp_fraction = 0.1;    // of the step spent accelerating (and as much decelerating)
  // Motor/controller error per action, seen by the encoders: common gain, per-wheel gain, per-wheel stiction
  // (wheel travel, metres; dominates the short wheel travel of a turn).
  double motor_gain_sd = 0.012, motor_wheel_gain_sd = 0.002, motor_stiction_sd_m = 0.0012;
  // Ground scatter per action, unseen: the base moves around the wheel motion.
  double ground_xy_sd_m = 0.0015, ground_theta_sd_deg = 0.15;
  double reference_temperature_c = 20.0;
  void validate() const;
};

enum class Mechanism {
  Null, SurfaceSlip, SurfaceSlipJitter, Backlash, ThresholdSlip, PayloadPull, BatteryGain, BatterySaturation,
  FloorSlope, GyroDrift, WrongWheelRadius, WrongTrackWidth, WheelAsymmetry, Latency, Bumps, TemperatureRadius,
  Collision, EncoderGlitch
};

// How a mechanism should show up: channel "seen" (true motion, odometry follows), "unseen" (true motion only),
// "odometry" (odometry error only); covariate a column name or previous_action, action_x_previous, heading, time,
// collided, none; form offset, scale, noise, mode, drift; component x, y, theta, xy, all.
struct Truth {
  std::string channel, covariate, form, component;
  std::vector<std::string> actions;  // of forward, turn_left, turn_right
};

std::string_view name(Mechanism m);  // snake_case, e.g. "surface_slip"; Null is "null"
std::optional<Mechanism> parse_mechanism(std::string_view name);
std::vector<Mechanism> all_mechanisms();  // without Null
std::vector<Truth> truth(Mechanism m);    // empty for Null

// Magnitudes of the hidden mechanisms at strength 1 (each about 0.5 to 2 sd of the base noise it competes with).
struct Magnitudes {
  std::string slip_floor = "carpet";
  double slip_fraction = 0.03;              // ground moves this much less than the wheel surface
  std::string jitter_floor = "tile";
  double jitter_slip_fraction = 0.02, jitter_yaw_sd_deg = 0.4;
  double backlash_wheel_deg = 2.7;          // dead band per wheel: ~0.8 deg of heading per turn reversal
  double threshold_payload_kg = 2.0, threshold_slip_fraction = 0.03;  // traction lost above the threshold
  double pull_deg_per_kg_m = -0.8;          // yaw per metre of forward travel per kg (-0.2 deg/kg a step)
  double battery_mean_v = 12.0, battery_gain_at_mean = -0.03, battery_gain_per_v = 0.04;
  double saturation_knee_v = 12.0, saturation_gain_per_v = 0.06;  // gain 1 - slope x (knee - V) below the knee
  double slope_drift_m = 0.0025, slope_downhill_deg = 30.0;       // world drift per step of motion
  double gyro_bias_walk_deg = 0.03, gyro_noise_sd_deg = 0.05;     // per step (1 s)
  double radius_error = 0.01, track_error = 0.02;                 // odometry's nominal vs actual
  double wheel_asymmetry = 0.005;           // right radius / left radius - 1
  double latency_s = 0.08;                  // motion starts this late (~3.6 % of it spills into the next step)
  std::string bump_floor = "wood";
  double bump_probability = 0.1, bump_xy_sd_m = 0.008, bump_yaw_sd_deg = 1.5;
  double radius_per_degc = 0.003;           // relative tyre growth per degree above the reference temperature
  double collision_block_min = 0.3, collision_block_max = 0.8;    // base stops after this fraction of the step
  std::string glitch_floor = "tile";
  double glitch_probability = 0.02;         // per wheel and substep
  int glitch_counts = 6;                    // ~0.16 deg of odometry heading per miscount
};

struct Scenario {
  std::vector<Mechanism> hidden;  // any number at once; Null entries are ignored
  int episodes = 60, steps_per_episode = 100;
  uint64_t seed = 1;
  double strength = 1.0;          // scales every hidden magnitude (not probabilities)
  Magnitudes magnitudes{};
  void validate() const;
};

// Columns: episode, step, action, true_*, odom_*, t, collided (about 15 % of forward steps; blocked only with
// Collision) and the covariates floor, battery_v, payload_kg, temperature_c, humidity, zone, lights, operator,
// motor_current_a (the last five are decoys; motor_current_a correlates ~0.6 with battery_v).
MeasurementLog generate(const Robot& robot, const Scenario& scenario);

}  // namespace ans::calib::mech
