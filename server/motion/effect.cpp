#include "server/motion/effect.h"

#include <cmath>

#include <nlohmann/json.hpp>

#include "common/error.h"
#include "server/motion/gmm.h"

namespace ans::motion {

namespace {

constexpr std::array<std::string_view, kNumEffectKinds> kNames = {
    "slip", "gain", "noise_scale", "backlash", "odometry_drift", "slope", "collision_slide", "bias", "scale",
    "mixture"};

constexpr std::array<std::string_view, kNumEffectKinds> kExplanations = {
    "The wheels slip on the ground, so the robot covers a fraction more or less than commanded depending on the "
    "covariate, and the wheel encoders do not see it, so the odometry error moves the opposite way.",
    "The drive delivers more or less motion depending on the covariate (e.g. battery voltage or payload), and the "
    "wheel encoders see the change, so the odometry follows the true motion.",
    "The motion noise grows or shrinks with the covariate (e.g. a rough floor or a low battery makes steps less "
    "repeatable).",
    "Play in the gears takes up part of the motion depending on the previous action (e.g. reversing the turn "
    "direction), and the motor encoders do not see the lost motion.",
    "The odometry error has a slowly varying bias that random-walks over an episode (e.g. a drifting gyro or a "
    "wheel radius that changes with temperature).",
    "The floor is tilted, so each step drifts downhill in a fixed world direction, which in the robot frame depends "
    "on the heading; the encoders do not see the drift.",
    "When the robot is blocked it moves only a fraction of the step and slides unpredictably, while the wheels keep "
    "turning, so the odometry reports motion that did not happen.",
    "A constant offset per action relative to the model (e.g. a misaligned caster making every forward step veer).",
    "Every increment is a constant factor larger or smaller than the model (e.g. a wrong wheel radius); on the "
    "odometry it is a scale error of the encoder-to-distance factor.",
    "The noise is multimodal: occasionally a different mechanism (e.g. a wheel hopping over a seam) produces "
    "increments from another mode the model lacks."};

bool allowed(EffectKind k, DependencyType d, Target t) {
  using D = DependencyType;
  switch (k) {
    case EffectKind::Slip: return t == Target::Actuation && (d == D::None || d == D::Numeric || d == D::Categorical || d == D::Time);
    case EffectKind::Gain: return t == Target::Actuation && (d == D::Numeric || d == D::Categorical || d == D::Time);
    case EffectKind::NoiseScale: return d == D::None || d == D::Numeric || d == D::Categorical || d == D::PreviousAction || d == D::Time;
    case EffectKind::Backlash: return t == Target::Actuation && d == D::PreviousAction;
    case EffectKind::OdometryDrift: return t == Target::Odometry && d == D::None;
    case EffectKind::Slope: return t == Target::Actuation && d == D::Heading;
    case EffectKind::CollisionSlide: return t == Target::Actuation && d == D::Collided;
    case EffectKind::Bias:
    case EffectKind::Scale:
    case EffectKind::Mixture: return d == D::None;
  }
  return false;
}

std::string_view dependency_label(const Effect& e) {
  switch (e.dependency) {
    case DependencyType::None: return "";
    case DependencyType::PreviousAction: return "previous_action";
    case DependencyType::Heading: return "heading";
    case DependencyType::Time: return "time";
    case DependencyType::Collided: return "collided";
    default: return e.depends_on;
  }
}

}  // namespace

std::string_view effect_name(EffectKind k) { return kNames[static_cast<int>(k)]; }
std::string_view explanation(EffectKind k) { return kExplanations[static_cast<int>(k)]; }
std::string_view target_name(Target t) { return t == Target::Actuation ? "actuation" : "odometry"; }

EffectKind parse_effect_kind(std::string_view name) {
  for (int i = 0; i < kNumEffectKinds; ++i)
    if (kNames[i] == name) return static_cast<EffectKind>(i);
  throw Error("unknown effect kind '" + std::string(name) +
              "' (slip, gain, noise_scale, backlash, odometry_drift, slope, collision_slide, bias, scale, mixture)");
}

int params_per_block(EffectKind k) {
  switch (k) {
    case EffectKind::OdometryDrift: return 3;
    case EffectKind::Slope: return 2;
    case EffectKind::CollisionSlide: return 2;
    case EffectKind::Bias: return 3;
    case EffectKind::Mixture: return 10;
    default: return 1;
  }
}

std::vector<std::string> param_names(EffectKind k) {
  switch (k) {
    case EffectKind::Slip:
    case EffectKind::Gain:
    case EffectKind::Backlash:
    case EffectKind::Scale: return {"fraction"};
    case EffectKind::NoiseScale: return {"log_std_factor"};
    case EffectKind::OdometryDrift: return {"walk_std_x_m", "walk_std_y_m", "walk_std_theta_rad"};
    case EffectKind::Slope: return {"drift_world_x_m", "drift_world_y_m"};
    case EffectKind::CollisionSlide: return {"fraction", "log_std_factor"};
    case EffectKind::Bias: return {"x_m", "y_m", "theta_rad"};
    case EffectKind::Mixture:
      return {"weight", "mean_x_m", "mean_y_m", "mean_theta_rad", "cov_xx", "cov_xy", "cov_xtheta", "cov_yy",
              "cov_ytheta", "cov_thetatheta"};
  }
  return {};
}

bool seen_by_odometry(EffectKind k) {
  return !(k == EffectKind::Slip || k == EffectKind::Backlash || k == EffectKind::Slope ||
           k == EffectKind::CollisionSlide);
}

int Effect::blocks() const {
  return (dependency == DependencyType::Categorical || dependency == DependencyType::PreviousAction)
             ? static_cast<int>(levels.size())
             : 1;
}

std::string Effect::label() const {
  std::string s = std::string(effect_name(kind)) + "/" + std::string(target_name(target)) + "/";
  bool first = true;
  for (int a = 0; a < kNumMoveActions; ++a)
    if ((actions_mask >> a) & 1u) {
      if (!first) s += "+";
      s += action_name(static_cast<Action>(a));
      first = false;
    }
  const auto dep = dependency_label(*this);
  if (!dep.empty()) {  // two appends: GCC 12 warns (-Wrestrict, a false positive) on "/" + std::string
    s += '/';
    s += dep;
  }
  return s;
}

void Effect::validate() const {
  const std::string what = "effect " + label();
  require(actions_mask != 0 && actions_mask < 8, what + ": needs at least one of forward, turn_left, turn_right");
  require(allowed(kind, dependency, target), what + ": this kind cannot have this target or depends_on");
  if (kind == EffectKind::Mixture)
    require(actions_mask == 1 || actions_mask == 2 || actions_mask == 4, what + ": a mixture applies to one action");
  if (dependency == DependencyType::Numeric || dependency == DependencyType::Categorical)
    require(!depends_on.empty(), what + ": depends_on names no covariate");
  if (dependency == DependencyType::Categorical || dependency == DependencyType::PreviousAction)
    require(!levels.empty(), what + ": a categorical effect needs levels");
  require(std::isfinite(center), what + ": center is not finite");
  const size_t n = static_cast<size_t>(blocks() * params_per_block(kind));
  require(values.size() == n, what + ": expected " + std::to_string(n) + " values, got " + std::to_string(values.size()));
  for (double v : values) require(std::isfinite(v), what + ": values must be finite");
  require(intervals.empty() || intervals.size() == 2 * n, what + ": intervals must match values");
  if (kind == EffectKind::OdometryDrift)
    for (double v : values) require(v >= 0.0, what + ": random-walk stds must be >= 0");
  if (kind == EffectKind::Mixture) {
    for (int b = 0; b < blocks(); ++b) {
      const double* p = values.data() + b * 10;
      require(p[0] >= 0.0 && p[0] < 1.0, what + ": mixture weight must be in [0, 1)");
      if (p[0] > 0.0) {
        Gaussian3 g;
        g.mean = {p[1], p[2], p[3]};
        g.cov = {p[4], p[5], p[6], p[5], p[7], p[8], p[6], p[8], p[9]};
        g.finalize(what);
      }
    }
  }
  if (kind == EffectKind::Slip || kind == EffectKind::Gain || kind == EffectKind::Backlash ||
      kind == EffectKind::Scale || kind == EffectKind::CollisionSlide) {
    // A fraction of -1 or less would reverse or stop the motion for a constant dependency.
    if (dependency != DependencyType::Numeric && dependency != DependencyType::Time) {
      const int p = params_per_block(kind);
      for (int b = 0; b < blocks(); ++b) require(values[b * p] > -1.0, what + ": fraction must be > -1");
    }
  }
}

nlohmann::json Effect::to_json() const {
  nlohmann::json j;
  j["effect"] = effect_name(kind);
  j["target"] = target_name(target);
  nlohmann::json acts = nlohmann::json::array();
  for (int a = 0; a < kNumMoveActions; ++a)
    if ((actions_mask >> a) & 1u) acts.push_back(action_name(static_cast<Action>(a)));
  j["actions"] = acts;
  const auto dep = dependency_label(*this);
  j["depends_on"] = dep.empty() ? nlohmann::json(nullptr) : nlohmann::json(std::string(dep));
  if (dependency == DependencyType::Numeric) j["covariate_type"] = "numeric";
  if (dependency == DependencyType::Categorical) j["covariate_type"] = "categorical";
  if (dependency == DependencyType::Numeric || dependency == DependencyType::Time) j["center"] = center;
  if (dependency == DependencyType::Categorical || dependency == DependencyType::PreviousAction) {
    j["levels"] = levels;
    if (dependency == DependencyType::Categorical) j["match"] = match == LevelMatch::Exact ? "exact" : "contains";
  }
  const int p = params_per_block(kind);
  j["param_names"] = param_names(kind);
  nlohmann::json vals = nlohmann::json::array(), ivs = nlohmann::json::array();
  for (int b = 0; b < blocks(); ++b) {
    nlohmann::json row = nlohmann::json::array(), irow = nlohmann::json::array();
    for (int i = 0; i < p; ++i) {
      row.push_back(values[b * p + i]);
      if (!intervals.empty()) irow.push_back({intervals[2 * (b * p + i)], intervals[2 * (b * p + i) + 1]});
    }
    vals.push_back(row);
    ivs.push_back(irow);
  }
  j["values"] = vals;
  if (!intervals.empty()) j["intervals_95"] = ivs;
  j["explanation"] = explanation(kind);
  if (!note.empty()) j["note"] = note;
  return j;
}

Effect Effect::from_json(const nlohmann::json& j) {
  require(j.is_object(), "effect spec must be a JSON object");
  Effect e;
  try {
    require(j.contains("effect") && j["effect"].is_string(), "effect spec: missing \"effect\" (the kind)");
    e.kind = parse_effect_kind(j["effect"].get<std::string>());
    const std::string target = j.value("target", std::string("actuation"));
    require(target == "actuation" || target == "odometry", "effect spec: target must be actuation or odometry");
    e.target = target == "actuation" ? Target::Actuation : Target::Odometry;
    if (e.kind == EffectKind::OdometryDrift) e.target = Target::Odometry;
    if (j.contains("actions")) {
      e.actions_mask = 0;
      for (const auto& a : j["actions"]) {
        const auto act = parse_action(a.get<std::string>());
        require(act && is_move(*act), "effect spec: unknown action '" + a.get<std::string>() + "'");
        e.actions_mask |= static_cast<uint8_t>(1u << index_of(*act));
      }
    }
    const auto dep = j.contains("depends_on") && !j["depends_on"].is_null() ? j["depends_on"].get<std::string>()
                                                                             : std::string();
    if (dep.empty()) e.dependency = DependencyType::None;
    else if (dep == "previous_action") e.dependency = DependencyType::PreviousAction;
    else if (dep == "heading") e.dependency = DependencyType::Heading;
    else if (dep == "time") e.dependency = DependencyType::Time;
    else if (dep == "collided") e.dependency = DependencyType::Collided;
    else {
      e.depends_on = dep;
      const std::string type = j.value("covariate_type", j.contains("levels") ? "categorical" : "numeric");
      require(type == "numeric" || type == "categorical", "effect spec: covariate_type must be numeric or categorical");
      e.dependency = type == "numeric" ? DependencyType::Numeric : DependencyType::Categorical;
    }
    e.center = j.value("center", 0.0);
    if (j.contains("levels")) e.levels = j["levels"].get<std::vector<std::string>>();
    if (e.dependency == DependencyType::PreviousAction && e.levels.empty())
      e.levels = {"start", "forward", "turn_left", "turn_right"};
    const std::string match = j.value("match", std::string("contains"));
    require(match == "exact" || match == "contains", "effect spec: match must be exact or contains");
    e.match = match == "exact" ? LevelMatch::Exact : LevelMatch::Contains;
    const int p = params_per_block(e.kind);
    if (j.contains("values")) {
      for (const auto& row : j["values"]) {
        require(row.is_array() && static_cast<int>(row.size()) == p,
                "effect spec: each values row needs " + std::to_string(p) + " numbers");
        for (const auto& v : row) e.values.push_back(v.get<double>());
      }
      if (j.contains("intervals_95"))
        for (const auto& row : j["intervals_95"])
          for (const auto& iv : row) {
            e.intervals.push_back(iv.at(0).get<double>());
            e.intervals.push_back(iv.at(1).get<double>());
          }
    } else {
      e.values.assign(static_cast<size_t>(e.blocks() * p), 0.0);
    }
    e.note = j.value("note", std::string());
  } catch (const nlohmann::json::exception& ex) {
    throw Error(std::string("effect spec: ") + ex.what());
  }
  e.validate();
  return e;
}

}  // namespace ans::motion
