#include "tests/calib/mechanism.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <random>

#include "common/error.h"
#include "common/geometry.h"
#include "common/rng.h"

namespace ans::calib::mech {

namespace {

using motion::Action;

constexpr std::array<std::string_view, 18> kNames = {
    "null", "surface_slip", "surface_slip_jitter", "backlash", "threshold_slip", "payload_pull", "battery_gain",
    "battery_saturation", "floor_slope", "gyro_drift", "wrong_wheel_radius", "wrong_track_width", "wheel_asymmetry",
    "latency", "bumps", "temperature_radius", "collision", "encoder_glitch"};
constexpr size_t kNumMechanisms = kNames.size();

// Column layout of the generated log.
enum Numeric { kBattery, kPayload, kTemperature, kHumidity, kCurrent, kNumNumeric };
enum Categorical { kFloor, kZone, kLights, kOperator, kNumCategorical };
const std::vector<std::string> kFloors = {"carpet", "tile", "wood"};

// Per-mechanism random streams, so enabling one mechanism never changes another's (or the base noise's) draws.
constexpr uint64_t kWorldStream = 1, kBaseStream = 2, kMechanismStream = 100;

int floor_code(const std::string& level) {
  const auto it = std::find(kFloors.begin(), kFloors.end(), level);
  require(it != kFloors.end(), "mechanism floor '" + level + "' is not one of carpet, tile, wood");
  return static_cast<int>(it - kFloors.begin());
}

// A fresh distribution per draw: a shared std::normal_distribution caches its second value and would leak draws
// between streams, unpairing logs that differ only in their mechanisms.
double gauss(Rng& rng) { return std::normal_distribution<double>()(rng); }

// Integral of the trapezoidal speed profile (unit peak) from 0 to t, t in [0, 1].
double profile_integral(double t, double ramp) {
  t = std::clamp(t, 0.0, 1.0);
  if (t < ramp) return t * t / (2.0 * ramp);
  if (t <= 1.0 - ramp) return ramp / 2.0 + (t - ramp);
  return (1.0 - ramp) - (1.0 - t) * (1.0 - t) / (2.0 * ramp);
}

// Body motion of a differential drive over one substep from the two wheels' ground travel (arc, midpoint heading).
Pose2 arc(double ds_left, double ds_right, double track, double extra_theta) {
  const double ds = 0.5 * (ds_left + ds_right);
  const double dtheta = (ds_right - ds_left) / track + extra_theta;
  return {ds * std::cos(0.5 * dtheta), ds * std::sin(0.5 * dtheta), dtheta};
}

struct Covariates {  // one row's values, before they go into the log's flat arrays
  std::array<double, kNumNumeric> num{};
  std::array<int32_t, kNumCategorical> code{};
};

// Actions, collided flags, covariates and the start pose of one episode: everything the world decides.
struct EpisodePlan {
  Pose2 T_world_start;
  std::vector<Action> actions;  // [0] = Stop
  std::vector<bool> collided;
  std::vector<Covariates> cov;
};

EpisodePlan plan_episode(int steps, Rng& rng) {
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  std::normal_distribution<double> n01;
  const auto pick = [&](int n) { return static_cast<int32_t>(std::min(n - 1, static_cast<int>(u01(rng) * n))); };
  EpisodePlan p;
  p.T_world_start = {u01(rng) * 10.0 - 5.0, u01(rng) * 10.0 - 5.0, wrap_angle(u01(rng) * 2.0 * kPi)};
  const double v_start = 12.45 + 0.3 * u01(rng), v_drop = 1.0 + 0.4 * u01(rng);
  const double payload = 3.0 * u01(rng);
  double temperature = 22.0 + 3.0 * n01(rng), humidity = 35.0 + 25.0 * u01(rng);
  Covariates c;
  c.code = {pick(3), pick(4), pick(2), pick(4)};
  int alternating_left = 0;
  for (int s = 0; s <= steps; ++s) {
    Action a = Action::Stop;
    if (s > 0) {
      const Action prev = p.actions.back();
      if (alternating_left > 0 && prev != Action::Forward && prev != Action::Stop) {
        // Runs of alternating turns make turn reversals (backlash, latency) frequent.
        a = prev == Action::TurnLeft ? Action::TurnRight : Action::TurnLeft;
        --alternating_left;
      } else {
        const double r = u01(rng);
        a = r < 0.55 ? Action::Forward : r < 0.775 ? Action::TurnLeft : Action::TurnRight;
        if (a != Action::Forward && u01(rng) < 0.15) alternating_left = 1 + pick(3);
      }
      if (u01(rng) < 1.0 / 30.0) c.code[kFloor] = (c.code[kFloor] + 1 + pick(2)) % 3;
      if (u01(rng) < 1.0 / 25.0) c.code[kZone] = pick(4);
      if (u01(rng) < 0.01) c.code[kLights] = 1 - c.code[kLights];
      temperature = std::clamp(temperature + 0.15 * n01(rng), 5.0, 40.0);
      humidity = std::clamp(humidity + 0.6 * n01(rng), 10.0, 95.0);
    }
    const double v_true = v_start - v_drop * s / std::max(1, steps);
    c.num[kBattery] = v_true + 0.02 * n01(rng);
    c.num[kPayload] = payload;
    c.num[kTemperature] = temperature;
    c.num[kHumidity] = humidity;
    // A decoy that follows the battery (rho ~0.6): the motor current of the drive electronics.
    c.num[kCurrent] = 1.2 + 0.15 * (0.6 * (v_true - 12.0) / 0.35 + 0.8 * n01(rng));
    p.actions.push_back(a);
    p.collided.push_back(a == Action::Forward && u01(rng) < 0.15);
    p.cov.push_back(c);
  }
  return p;
}

struct Active {
  std::array<bool, kNumMechanisms> on{};
  bool operator()(Mechanism m) const { return on[static_cast<size_t>(m)]; }
};

// The physical state carried between steps of an episode.
struct Drive {
  Pose2 T_world_robot, T_odom_robot;
  std::array<double, 2> motor_rad{}, wheel_rad{};  // [left, right]; encoders on the motor, gear play between
  std::array<long, 2> counts{}, glitch_counts{};
  std::array<double, 2> previous_total_rad{};      // the last action's motor angle, for latency spill-over
  double gyro_bias_rad_s = 0.0;
};

class Simulator {
 public:
  Simulator(const Robot& robot, const Scenario& s) : robot_(robot), m_(s.magnitudes) {
    for (Mechanism h : s.hidden) active_.on[static_cast<size_t>(h)] = h != Mechanism::Null;
    scale(s.strength);
    slip_floor_ = floor_code(m_.slip_floor);
    jitter_floor_ = floor_code(m_.jitter_floor);
    bump_floor_ = floor_code(m_.bump_floor);
    glitch_floor_ = floor_code(m_.glitch_floor);
    const int n = robot_.substeps;
    const double delay = active_(Mechanism::Latency) ? m_.latency_s / robot_.step_duration_s : 0.0;
    const double area = 1.0 - robot_.ramp_fraction;
    for (int j = 0; j < n; ++j) {
      const double t0 = static_cast<double>(j) / n, t1 = static_cast<double>(j + 1) / n;
      const auto share = [&](double shift) {
        return (profile_integral(t1 - shift, robot_.ramp_fraction) - profile_integral(t0 - shift, robot_.ramp_fraction)) / area;
      };
      current_share_.push_back(share(delay));
      previous_share_.push_back(share(delay - 1.0));
    }
    count_rad_ = 2.0 * kPi / robot_.encoder_counts_per_rev;
    odom_radius_m_ = robot_.nominal_wheel_radius_m * (active_(Mechanism::WrongWheelRadius) ? 1.0 + m_.radius_error : 1.0);
    odom_track_m_ = robot_.nominal_track_width_m * (active_(Mechanism::WrongTrackWidth) ? 1.0 + m_.track_error : 1.0);
    radius_m_ = {robot_.wheel_radius_left_m, robot_.wheel_radius_right_m};
    if (active_(Mechanism::WheelAsymmetry)) {
      radius_m_[0] *= 1.0 - 0.5 * m_.wheel_asymmetry;
      radius_m_[1] *= 1.0 + 0.5 * m_.wheel_asymmetry;
    }
  }

  void reset(const Pose2& T_world_start) {
    drive_ = Drive{};
    drive_.T_world_robot = T_world_start;
    // The gears start as if last driven forward: the first backward rotation of a wheel crosses the dead band.
    const double half_play = 0.5 * deg2rad(active_(Mechanism::Backlash) ? m_.backlash_wheel_deg : 0.0);
    drive_.wheel_rad = {-half_play, -half_play};
  }

  // One action; rng streams are per purpose so that paired logs stay paired.
  void step(Action a, bool collided, const Covariates& c, Rng& base, std::vector<Rng>& mech) {
    const int n = robot_.substeps;
    const double sqrt_n = std::sqrt(static_cast<double>(n));
    std::uniform_real_distribution<double> u01(0.0, 1.0);
    const auto rng_of = [&](Mechanism m) -> Rng& { return mech[static_cast<size_t>(m)]; };
    const bool on_floor_slip = active_(Mechanism::SurfaceSlip) && c.code[kFloor] == slip_floor_;
    const bool on_floor_jitter = active_(Mechanism::SurfaceSlipJitter) && c.code[kFloor] == jitter_floor_;
    const double payload = c.num[kPayload], volts = c.num[kBattery], temperature = c.num[kTemperature];

    // Controller: the commanded wheel travel sized with its own radius/track, run open-loop in time.
    std::array<double, 2> travel_m{robot_.forward_m, robot_.forward_m};
    if (a != Action::Forward) {
      const double arc_m = deg2rad(robot_.turn_deg) * robot_.controller_track_width_m / 2.0;
      travel_m = a == Action::TurnLeft ? std::array<double, 2>{-arc_m, arc_m} : std::array<double, 2>{arc_m, -arc_m};
    }
    // Motor speed follows the supply voltage (feed-forward only partly compensates it).
    double gain = 1.0;
    if (active_(Mechanism::BatteryGain))
      gain *= 1.0 + m_.battery_gain_at_mean + m_.battery_gain_per_v * (volts - m_.battery_mean_v);
    if (active_(Mechanism::BatterySaturation))
      gain *= 1.0 - m_.saturation_gain_per_v * std::max(0.0, m_.saturation_knee_v - volts);
    const double common = robot_.motor_gain_sd * gauss(base);
    std::array<double, 2> total_rad{};
    for (int w = 0; w < 2; ++w) {
      const double own = robot_.motor_wheel_gain_sd * gauss(base);
      const double stiction_m = robot_.motor_stiction_sd_m * gauss(base);
      total_rad[w] = gain * (travel_m[w] * (1.0 + common + own) + (travel_m[w] < 0.0 ? -stiction_m : stiction_m)) /
                     robot_.controller_wheel_radius_m;
    }

    // Ground: slip fractions, tyre growth, and the per-step events.
    double slip = 0.0;
    if (on_floor_slip) slip += m_.slip_fraction;
    if (on_floor_jitter) slip += m_.jitter_slip_fraction;
    if (active_(Mechanism::ThresholdSlip) && payload > m_.threshold_payload_kg) slip += m_.threshold_slip_fraction;
    std::array<double, 2> radius_m = radius_m_;
    if (active_(Mechanism::TemperatureRadius))
      for (double& r : radius_m) r *= 1.0 + m_.radius_per_degc * (temperature - robot_.reference_temperature_c);
    int block_from = n;  // substeps from here on the base is blocked
    if (active_(Mechanism::Collision) && collided) {
      Rng& r = rng_of(Mechanism::Collision);
      const double f = m_.collision_block_min + (m_.collision_block_max - m_.collision_block_min) * u01(r);
      block_from = static_cast<int>(std::lround(f * n));
    }
    int bump_at = -1;
    Pose2 bump;
    if (active_(Mechanism::Bumps) && c.code[kFloor] == bump_floor_) {
      Rng& r = rng_of(Mechanism::Bumps);
      if (u01(r) < m_.bump_probability) {
        bump_at = std::min(n - 1, static_cast<int>(u01(r) * n));
        bump = {m_.bump_xy_sd_m * gauss(r), m_.bump_xy_sd_m * gauss(r), deg2rad(m_.bump_yaw_sd_deg) * gauss(r)};
      }
    }
    const double half_play = 0.5 * deg2rad(active_(Mechanism::Backlash) ? m_.backlash_wheel_deg : 0.0);
    const double slope_per_substep = (active_(Mechanism::FloorSlope) ? m_.slope_drift_m : 0.0) / n;
    const double downhill = deg2rad(m_.slope_downhill_deg);
    const double dt = robot_.step_duration_s / n;

    for (int j = 0; j < n; ++j) {
      // Motor: this action's profile (delayed by latency) plus the previous action's tail.
      std::array<double, 2> ground_m{};
      bool moving = false;
      for (int w = 0; w < 2; ++w) {
        const double dmotor = current_share_[j] * total_rad[w] + previous_share_[j] * drive_.previous_total_rad[w];
        moving = moving || dmotor != 0.0;
        drive_.motor_rad[w] += dmotor;
        // Gear play: the wheel follows the motor only once the dead band is crossed.
        const double wheel = std::clamp(drive_.wheel_rad[w], drive_.motor_rad[w] - half_play, drive_.motor_rad[w] + half_play);
        ground_m[w] = radius_m[w] * (wheel - drive_.wheel_rad[w]) * (1.0 - slip);
        drive_.wheel_rad[w] = wheel;
      }
      // True body motion: wheels, then the unseen ground effects.
      const bool blocked = j >= block_from;
      double extra_theta = deg2rad(robot_.ground_theta_sd_deg) / sqrt_n * gauss(base);
      const double nx = robot_.ground_xy_sd_m / sqrt_n * gauss(base), ny = robot_.ground_xy_sd_m / sqrt_n * gauss(base);
      if (on_floor_jitter) extra_theta += deg2rad(m_.jitter_yaw_sd_deg) / sqrt_n * gauss(rng_of(Mechanism::SurfaceSlipJitter));
      Pose2 inc{nx, ny, extra_theta};
      if (!blocked) {
        const Pose2 body = arc(ground_m[0], ground_m[1], robot_.track_width_m,
                               active_(Mechanism::PayloadPull)
                                   ? deg2rad(m_.pull_deg_per_kg_m) * payload * 0.5 * (ground_m[0] + ground_m[1])
                                   : 0.0);
        inc = {body.x + nx, body.y + ny, body.theta + extra_theta};
        if (moving && slope_per_substep != 0.0) {
          // Gravity along the tilt, in the world frame, rotated into the robot's current frame.
          const double heading = drive_.T_world_robot.theta;
          inc.x += slope_per_substep * std::cos(downhill - heading);
          inc.y += slope_per_substep * std::sin(downhill - heading);
        }
      }
      if (j == bump_at) inc = {inc.x + bump.x, inc.y + bump.y, inc.theta + bump.theta};
      drive_.T_world_robot = drive_.T_world_robot * inc;

      // Encoders (on the motors, quantised, sometimes miscounting) and the odometry that integrates them.
      std::array<double, 2> odom_m{};
      for (int w = 0; w < 2; ++w) {
        if (active_(Mechanism::EncoderGlitch) && c.code[kFloor] == glitch_floor_) {
          Rng& r = rng_of(Mechanism::EncoderGlitch);
          if (u01(r) < m_.glitch_probability) drive_.glitch_counts[w] += u01(r) < 0.5 ? -m_.glitch_counts : m_.glitch_counts;
        }
        const long counts = static_cast<long>(std::floor(drive_.motor_rad[w] / count_rad_)) + drive_.glitch_counts[w];
        odom_m[w] = static_cast<double>(counts - drive_.counts[w]) * count_rad_ * odom_radius_m_;
        drive_.counts[w] = counts;
      }
      Pose2 odom_inc = arc(odom_m[0], odom_m[1], odom_track_m_, 0.0);
      if (active_(Mechanism::GyroDrift)) {
        // Heading from a gyro: the true yaw rate plus a wandering bias and white noise.
        const double yaw = inc.theta + drive_.gyro_bias_rad_s * dt +
                           deg2rad(m_.gyro_noise_sd_deg) / sqrt_n * gauss(rng_of(Mechanism::GyroDrift));
        const double ds = 0.5 * (odom_m[0] + odom_m[1]);
        odom_inc = {ds * std::cos(0.5 * yaw), ds * std::sin(0.5 * yaw), yaw};
      }
      drive_.T_odom_robot = drive_.T_odom_robot * odom_inc;
    }
    drive_.previous_total_rad = total_rad;
    if (active_(Mechanism::GyroDrift))
      drive_.gyro_bias_rad_s += deg2rad(m_.gyro_bias_walk_deg) / robot_.step_duration_s * gauss(rng_of(Mechanism::GyroDrift));
  }

  const Drive& drive() const { return drive_; }

 private:
  void scale(double s) {
    for (double* v : {&m_.slip_fraction, &m_.jitter_slip_fraction, &m_.jitter_yaw_sd_deg, &m_.backlash_wheel_deg,
                      &m_.threshold_slip_fraction, &m_.pull_deg_per_kg_m, &m_.battery_gain_at_mean,
                      &m_.battery_gain_per_v, &m_.saturation_gain_per_v, &m_.slope_drift_m, &m_.gyro_bias_walk_deg,
                      &m_.gyro_noise_sd_deg, &m_.radius_error, &m_.track_error, &m_.wheel_asymmetry, &m_.latency_s,
                      &m_.bump_xy_sd_m, &m_.bump_yaw_sd_deg, &m_.radius_per_degc})
      *v *= s;
    // Collisions: strength scales the share of the step that is lost.
    m_.collision_block_min = std::clamp(1.0 - s * (1.0 - m_.collision_block_min), 0.0, 1.0);
    m_.collision_block_max = std::clamp(1.0 - s * (1.0 - m_.collision_block_max), 0.0, 1.0);
    m_.glitch_counts = static_cast<int>(std::lround(s * m_.glitch_counts));
  }

  const Robot& robot_;
  Magnitudes m_;
  Active active_;
  int slip_floor_ = 0, jitter_floor_ = 0, bump_floor_ = 0, glitch_floor_ = 0;
  std::vector<double> current_share_, previous_share_;  // per substep, of an action's motor angle
  double count_rad_ = 0.0, odom_radius_m_ = 0.0, odom_track_m_ = 0.0;
  std::array<double, 2> radius_m_{};
  Drive drive_;
};

}  // namespace

void Robot::validate() const {
  require(wheel_radius_left_m > 0 && wheel_radius_right_m > 0 && controller_wheel_radius_m > 0 &&
              nominal_wheel_radius_m > 0, "robot: wheel radii must be positive");
  require(track_width_m > 0 && controller_track_width_m > 0 && nominal_track_width_m > 0,
          "robot: track widths must be positive");
  require(encoder_counts_per_rev > 0, "robot: encoder_counts_per_rev must be positive");
  require(step_duration_s > 0 && substeps >= 4, "robot: step_duration_s must be positive and substeps >= 4");
  require(ramp_fraction > 0 && ramp_fraction <= 0.5, "robot: ramp_fraction must be in (0, 0.5]");
  require(motor_gain_sd >= 0 && motor_wheel_gain_sd >= 0 && motor_stiction_sd_m >= 0 && ground_xy_sd_m >= 0 &&
              ground_theta_sd_deg >= 0, "robot: noise sds must be non-negative");
}

void Scenario::validate() const {
  require(episodes >= 1 && steps_per_episode >= 1, "scenario: episodes and steps_per_episode must be >= 1");
  require(strength >= 0 && std::isfinite(strength), "scenario: strength must be finite and >= 0");
  require(magnitudes.collision_block_min >= 0 && magnitudes.collision_block_min <= magnitudes.collision_block_max &&
              magnitudes.collision_block_max <= 1, "scenario: collision block fractions must satisfy 0 <= min <= max <= 1");
  require(magnitudes.bump_probability >= 0 && magnitudes.bump_probability <= 1 &&
              magnitudes.glitch_probability >= 0 && magnitudes.glitch_probability <= 1,
          "scenario: probabilities must be in [0, 1]");
  for (Mechanism m : hidden)
    require(static_cast<size_t>(m) < kNumMechanisms, "scenario: unknown mechanism");
}

std::string_view name(Mechanism m) { return kNames[static_cast<size_t>(m)]; }

std::optional<Mechanism> parse_mechanism(std::string_view n) {
  for (size_t i = 0; i < kNumMechanisms; ++i)
    if (kNames[i] == n) return static_cast<Mechanism>(i);
  return std::nullopt;
}

std::vector<Mechanism> all_mechanisms() {
  std::vector<Mechanism> out;
  for (size_t i = 1; i < kNumMechanisms; ++i) out.push_back(static_cast<Mechanism>(i));
  return out;
}

std::vector<Truth> truth(Mechanism m) {
  const std::vector<std::string> all = {"forward", "turn_left", "turn_right"}, turns = {"turn_left", "turn_right"},
                                 forward = {"forward"};
  switch (m) {
    case Mechanism::Null: return {};
    case Mechanism::SurfaceSlip: return {{"unseen", "floor", "scale", "all", all}};
    case Mechanism::SurfaceSlipJitter:
      return {{"unseen", "floor", "scale", "all", all}, {"unseen", "floor", "noise", "theta", all}};
    case Mechanism::Backlash:
      return {{"unseen", "previous_action", "offset", "theta", turns},
              {"unseen", "previous_action", "offset", "theta", forward}};
    case Mechanism::ThresholdSlip: return {{"unseen", "payload_kg", "scale", "all", all}};
    case Mechanism::PayloadPull: return {{"unseen", "payload_kg", "offset", "theta", forward}};
    case Mechanism::BatteryGain: return {{"seen", "battery_v", "scale", "all", all}};
    case Mechanism::BatterySaturation: return {{"seen", "battery_v", "scale", "all", all}};
    case Mechanism::FloorSlope: return {{"unseen", "heading", "offset", "xy", all}};
    case Mechanism::GyroDrift: return {{"odometry", "none", "drift", "theta", all}};
    case Mechanism::WrongWheelRadius: return {{"odometry", "none", "scale", "all", all}};
    case Mechanism::WrongTrackWidth: return {{"odometry", "none", "scale", "theta", turns}};
    case Mechanism::WheelAsymmetry: return {{"unseen", "none", "offset", "theta", forward}};
    case Mechanism::Latency: return {{"seen", "action_x_previous", "offset", "all", all}};
    case Mechanism::Bumps: return {{"unseen", "floor", "mode", "all", all}};
    case Mechanism::TemperatureRadius: return {{"unseen", "temperature_c", "scale", "all", all}};
    case Mechanism::Collision:
      return {{"unseen", "collided", "scale", "x", forward}, {"unseen", "collided", "noise", "x", forward}};
    case Mechanism::EncoderGlitch: return {{"odometry", "floor", "noise", "all", all}};
  }
  return {};
}

MeasurementLog generate(const Robot& robot, const Scenario& s) {
  robot.validate();
  s.validate();
  MeasurementLog log;
  log.files = {"mechanism:" + std::to_string(s.seed)};
  log.has_t = true;
  log.has_collided = true;
  log.schema.numeric = {"battery_v", "payload_kg", "temperature_c", "humidity", "motor_current_a"};
  log.schema.categorical = {{"floor", kFloors},
                            {"zone", {"a", "b", "c", "d"}},
                            {"lights", {"on", "off"}},
                            {"operator", {"alice", "bob", "chen", "dana"}}};
  log.covariate_order = {"floor", "battery_v", "payload_kg", "temperature_c", "humidity",
                         "zone", "lights", "operator", "motor_current_a"};
  Rng world = make_rng(s.seed, kWorldStream), base = make_rng(s.seed, kBaseStream);
  std::vector<Rng> mech;
  for (size_t i = 0; i < kNumMechanisms; ++i) mech.push_back(make_rng(s.seed, kMechanismStream + i));
  Simulator sim(robot, s);
  const size_t rows = static_cast<size_t>(s.episodes) * static_cast<size_t>(s.steps_per_episode + 1);
  log.rows.reserve(rows);
  log.numeric.reserve(rows * kNumNumeric);
  log.codes.reserve(rows * kNumCategorical);
  for (int e = 0; e < s.episodes; ++e) {
    const EpisodePlan plan = plan_episode(s.steps_per_episode, world);
    log.episodes.push_back({"ep" + std::to_string(e), 0, static_cast<int>(log.rows.size()), s.steps_per_episode + 1});
    sim.reset(plan.T_world_start);
    for (int k = 0; k <= s.steps_per_episode; ++k) {
      const size_t ks = static_cast<size_t>(k);
      if (k > 0) sim.step(plan.actions[ks], plan.collided[ks], plan.cov[ks], base, mech);
      LogRow row;
      row.episode = e;
      row.step = k;
      row.action = plan.actions[ks];
      row.T_world_robot = sim.drive().T_world_robot;
      row.T_odom_robot = sim.drive().T_odom_robot;
      row.t = k * robot.step_duration_s;
      row.collided = plan.collided[ks];
      log.rows.push_back(row);
      log.numeric.insert(log.numeric.end(), plan.cov[ks].num.begin(), plan.cov[ks].num.end());
      log.codes.insert(log.codes.end(), plan.cov[ks].code.begin(), plan.cov[ks].code.end());
    }
  }
  return log;
}

}  // namespace ans::calib::mech
