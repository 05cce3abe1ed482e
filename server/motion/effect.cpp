#include "server/motion/effect.h"

#include <cmath>
#include <cstdio>

#include <nlohmann/json.hpp>

#include "common/error.h"
#include "server/motion/expression.h"
#include "server/motion/gmm.h"

namespace ans::motion {

namespace {

constexpr std::array<std::string_view, kNumEffectKinds> kNames = {
    "slip", "gain", "noise_scale", "backlash", "odometry_drift", "slope", "collision_slide", "bias", "scale",
    "mixture", "term"};

constexpr std::array<std::string_view, kNumEffectKinds> kExplanations = {
    "The wheels slip on the ground, so the robot covers a fraction more or less than commanded depending on the "
    "covariate, and the wheel encoders do not see it, so the odometry error moves the opposite way.",
    "The drive delivers more or less motion depending on the covariate (e.g. battery voltage or payload), and the "
    "wheel encoders see the change, so the odometry follows the true motion.",
    "The motion noise grows or shrinks with the covariate (e.g. a rough floor or a low battery makes steps less "
    "repeatable).",
    "Play in the gears takes up part of the motion depending on the previous action (e.g. reversing the turn "
    "direction), and the motor encoders do not see the lost motion.",
    "The odometry error has a slowly varying bias that random-walks over an episode, plus white noise of its own "
    "(e.g. a gyro's bias walk and angle random walk, or a wheel radius that changes with temperature).",
    "The floor is tilted, so each step drifts downhill in a fixed world direction, which in the robot frame depends "
    "on the heading; the encoders do not see the drift.",
    "When the robot is blocked it moves only a fraction of the step and slides unpredictably, while the wheels keep "
    "turning, so the odometry reports motion that did not happen.",
    "A constant offset per action relative to the model (e.g. a misaligned caster making every forward step veer).",
    "Every increment is a constant factor larger or smaller than the model (e.g. a wrong wheel radius); on the "
    "odometry it is a scale error of the encoder-to-distance factor.",
    "The noise is multimodal: occasionally a different mechanism (e.g. a wheel hopping over a seam) produces "
    "increments from another mode the model lacks.",
    "A point of the effect grammar: a channel (seen, unseen, odometry), a form (offset, scale, noise) of one "
    "component, and what it depends on."};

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
    case EffectKind::Term: return true;  // checked in validate_term
  }
  return false;
}

bool numeric_like(DependencyType d) { return d == DependencyType::Numeric || d == DependencyType::Time; }

bool has_levels(DependencyType d) {
  return d == DependencyType::Categorical || d == DependencyType::PreviousAction || d == DependencyType::ActionPrevious;
}

std::string_view dependency_label(const Effect& e) {
  switch (e.dependency) {
    case DependencyType::None: return "";
    case DependencyType::PreviousAction: return "previous_action";
    case DependencyType::Heading: return "heading";
    case DependencyType::Time: return "time";
    case DependencyType::Collided: return "collided";
    case DependencyType::ActionPrevious: return "action_x_previous";
    case DependencyType::Expression: return "expression";
    default: return e.depends_on;
  }
}

}  // namespace

std::string_view effect_name(EffectKind k) { return kNames[static_cast<int>(k)]; }
std::string_view explanation(EffectKind k) { return kExplanations[static_cast<int>(k)]; }
std::string_view target_name(Target t) { return t == Target::Actuation ? "actuation" : "odometry"; }

std::string_view channel_name(Channel c) {
  return c == Channel::Seen ? "seen" : c == Channel::Unseen ? "unseen" : "odometry";
}
std::string_view form_name(Form f) {
  return f == Form::Offset ? "offset" : f == Form::Scale ? "scale" : f == Form::Noise ? "noise" : "mode";
}
std::string_view shape_name(Shape s) { return s == Shape::Linear ? "linear" : s == Shape::Step ? "step" : "hinge"; }
std::string_view component_name(int c) { return c == 0 ? "x" : c == 1 ? "y" : c == 2 ? "theta" : "all"; }

EffectKind parse_effect_kind(std::string_view name) {
  for (int i = 0; i < kNumEffectKinds; ++i)
    if (kNames[i] == name) return static_cast<EffectKind>(i);
  throw Error("unknown effect kind '" + std::string(name) +
              "' (slip, gain, noise_scale, backlash, odometry_drift, slope, collision_slide, bias, scale, mixture, "
              "term)");
}

int params_per_block(EffectKind k) {
  switch (k) {
    case EffectKind::OdometryDrift: return 6;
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
    case EffectKind::OdometryDrift:
      return {"walk_std_x_m", "walk_std_y_m", "walk_std_theta_rad", "white_std_x_m", "white_std_y_m", "white_std_theta_rad"};
    case EffectKind::Slope: return {"drift_world_x_m", "drift_world_y_m"};
    case EffectKind::CollisionSlide: return {"fraction", "log_std_factor"};
    case EffectKind::Bias: return {"x_m", "y_m", "theta_rad"};
    case EffectKind::Mixture:
      return {"weight", "mean_x_m", "mean_y_m", "mean_theta_rad", "cov_xx", "cov_xy", "cov_xtheta", "cov_yy",
              "cov_ytheta", "cov_thetatheta"};
    case EffectKind::Term: return {};  // Effect::param_names()
  }
  return {};
}

bool seen_by_odometry(EffectKind k) {
  return !(k == EffectKind::Slip || k == EffectKind::Backlash || k == EffectKind::Slope ||
           k == EffectKind::CollisionSlide);
}

int Effect::blocks() const { return has_levels(dependency) ? static_cast<int>(levels.size()) : 1; }

int Effect::params_per_block() const {
  if (kind != EffectKind::Term) return motion::params_per_block(kind);
  if (form == Form::Mode) return 2;
  if (dependency == DependencyType::Expression) return static_cast<int>(parameters.size());
  if (numeric_like(dependency)) return shape == Shape::Hinge ? 3 : 2;
  if (dependency == DependencyType::Heading) return 2;
  return 1;
}

std::vector<std::string> Effect::param_names() const {
  if (kind != EffectKind::Term) return motion::param_names(kind);
  if (form == Form::Mode) return {"weight", "sd_relative_to_base"};
  const std::string unit = component == 2 ? "rad" : component < 0 ? "" : "m";
  std::string base = form == Form::Offset  ? "offset_" + unit
                     : form == Form::Scale ? std::string("fraction")
                     : channel == Channel::Unseen ? "std_" + (unit.empty() ? std::string("nominal") : unit)
                                                  : std::string("log_std_factor");
  if (numeric_like(dependency)) {
    if (shape == Shape::Linear) return {base + "_at_center", base + "_per_unit"};
    if (shape == Shape::Step) return {base + "_below_knot", base + "_from_knot"};
    return {base + "_at_knot", base + "_per_unit_below", base + "_per_unit_above"};
  }
  if (dependency == DependencyType::Heading) return {base + "_cos_heading", base + "_sin_heading"};
  if (dependency == DependencyType::Expression) return parameters;
  return {base};
}

std::string Effect::named_as() const {
  if (kind != EffectKind::Term) return std::string(effect_name(kind));
  using D = DependencyType;
  const bool main = component < 0 || (component == 0 && actions_mask == 1) || (component == 2 && !(actions_mask & 1));
  switch (form) {
    case Form::Scale:
      if (!main) return "";
      if (channel == Channel::Unseen) {
        if (dependency == D::PreviousAction || dependency == D::ActionPrevious) return "backlash";
        if (dependency == D::Collided) return "collision_slide";
        return "slip";
      }
      if (channel == Channel::Seen) return dependency == D::None ? "scale" : "gain";
      return dependency == D::None ? "scale" : "";
    case Form::Offset:
      if (dependency == D::None) return "bias";
      if (dependency == D::Heading && channel == Channel::Unseen) return "slope";
      if ((dependency == D::PreviousAction || dependency == D::ActionPrevious) && channel == Channel::Unseen)
        return "backlash";
      return "";
    case Form::Noise: return channel == Channel::Unseen ? "" : "noise_scale";
    case Form::Mode: return "";
  }
  return "";
}

std::string Effect::explanation() const {
  if (kind != EffectKind::Term) return std::string(motion::explanation(kind));
  std::string s;
  switch (channel) {
    case Channel::Seen:
      s = "The drive itself moves differently and the wheel encoders measure it, so the odometry follows the truth: ";
      break;
    case Channel::Unseen:
      s = "The base moves differently from what the wheels turn (slip, play in the gears, a push or a tilt) and the "
          "encoders do not see it, so the odometry error moves the opposite way: ";
      break;
    case Channel::Odometry:
      s = "Only the measurement is wrong (the true motion is as modelled): the odometry reports ";
      break;
  }
  const std::string comp = component < 0 ? "whole" : std::string(component_name(component));
  if (form == Form::Mode) s += "now and then an extra kick to the " + comp + " increment";
  else if (form == Form::Offset) s += "an offset of the " + comp + " increment";
  else if (form == Form::Scale) s += channel == Channel::Odometry ? "a scale error of the " + comp + " increment" : "the " + comp + " increment scaled";
  else s += "more or less scatter in the " + comp + " increment";
  switch (dependency) {
    case DependencyType::None: s += " on every step"; break;
    case DependencyType::Numeric:
    case DependencyType::Time:
      s += ", " + std::string(shape == Shape::Linear ? "linear in " : shape == Shape::Step ? "switching at a threshold of "
                                                                                          : "with a knee in ");
      s += dependency == DependencyType::Time ? "time" : depends_on;
      break;
    case DependencyType::Categorical: s += ", depending on " + depends_on; break;
    case DependencyType::PreviousAction: s += ", depending on the previous action"; break;
    case DependencyType::ActionPrevious: s += ", depending on the action together with the previous one"; break;
    case DependencyType::Heading: s += ", varying with the heading (a fixed direction in the world)"; break;
    case DependencyType::Collided: s += " on blocked steps"; break;
    case DependencyType::Expression: s += " given by the user's expression " + expr; break;
  }
  return s + ".";
}

// "turn_left after turn_right" -> (action index, previous index with 3 = start); false when malformed.
bool parse_action_previous(const std::string& level, int& action, int& previous) {
  const auto pos = level.find(" after ");
  if (pos == std::string::npos) return false;
  const auto a = parse_action(level.substr(0, pos));
  const std::string p = level.substr(pos + 7);
  if (!a || !is_move(*a)) return false;
  action = index_of(*a);
  if (p == "start" || p == "stop") {
    previous = 3;
    return true;
  }
  const auto b = parse_action(p);
  if (!b || !is_move(*b)) return false;
  previous = index_of(*b);
  return true;
}

std::string Effect::label() const {
  std::string s = kind == EffectKind::Term ? std::string(channel_name(channel)) + "_" + std::string(form_name(form)) +
                                                 "_" + std::string(component_name(component)) + "/"
                                           : std::string(effect_name(kind)) + "/" + std::string(target_name(target)) + "/";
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
  if (kind == EffectKind::Term && numeric_like(dependency) && shape != Shape::Linear) {
    s += ':';
    s += shape_name(shape);
    char k[32];
    std::snprintf(k, sizeof k, "@%.4g", knot);
    s += k;
  }
  if (dependency == DependencyType::Expression) {
    s += '(';
    s += expr;
    s += ')';
  }
  return s;
}

void Effect::validate() const {
  const std::string what = "effect " + label();
  require(actions_mask != 0 && actions_mask < 8, what + ": needs at least one of forward, turn_left, turn_right");
  require(allowed(kind, dependency, target), what + ": this kind cannot have this target or depends_on");
  require(kind == EffectKind::Term || (dependency != DependencyType::ActionPrevious && dependency != DependencyType::Expression),
          what + ": action_x_previous and expressions are for grammar terms (\"effect\": \"term\")");
  if (dependency == DependencyType::Expression) {
    require(!parameters.empty(), what + ": an expression needs \"parameters\" (the names to fit)");
    expression_names(expr, parameters);  // syntax; names are checked against the logs at bind
  }
  if (kind == EffectKind::Term) {
    require(component >= -1 && component <= 2, what + ": component must be x, y, theta or all");
    require(component >= 0 || form != Form::Offset, what + ": an offset needs one component (x, y or theta)");
    require(dependency != DependencyType::Heading || (form != Form::Noise && form != Form::Mode),
            what + ": heading harmonics are for offset and scale");
    if (form == Form::Mode) {
      require(channel == Channel::Unseen, what + ": a mode is for the unseen channel (seen and odometry modes: \"mixture\")");
      require(!numeric_like(dependency) && dependency != DependencyType::Expression,
              what + ": a mode depends on levels (or nothing), not on a numeric covariate");
      for (int b = 0; b < blocks() && values.size() == static_cast<size_t>(2 * blocks()); ++b)
        require(values[static_cast<size_t>(2 * b)] >= 0.0 && values[static_cast<size_t>(2 * b)] <= 0.5 &&
                    values[static_cast<size_t>(2 * b + 1)] >= 0.0,
                what + ": a mode's weight must be in [0, 0.5] and its sd >= 0");
    }
    require(shape == Shape::Linear || numeric_like(dependency), what + ": step and hinge shapes need a numeric covariate or time");
    require(std::isfinite(knot), what + ": knot is not finite");
    if (dependency == DependencyType::ActionPrevious)
      for (const auto& l : levels) {
        int a, p;
        require(parse_action_previous(l, a, p), what + ": level '" + l + "' is not '<action> after <previous action>'");
      }
  }
  if (kind == EffectKind::Mixture)
    require(actions_mask == 1 || actions_mask == 2 || actions_mask == 4, what + ": a mixture applies to one action");
  if (dependency == DependencyType::Numeric || dependency == DependencyType::Categorical)
    require(!depends_on.empty(), what + ": depends_on names no covariate");
  if (dependency == DependencyType::Categorical || dependency == DependencyType::PreviousAction)
    require(!levels.empty(), what + ": a categorical effect needs levels");
  require(std::isfinite(center), what + ": center is not finite");
  const size_t n = static_cast<size_t>(blocks() * params_per_block());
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
  if (kind == EffectKind::Term && form == Form::Scale && channel != Channel::Odometry && !numeric_like(dependency) &&
      dependency != DependencyType::Heading && dependency != DependencyType::Expression)
    for (double v : values) require(v > -1.0, what + ": fraction must be > -1");
  if (kind == EffectKind::Slip || kind == EffectKind::Gain || kind == EffectKind::Backlash ||
      kind == EffectKind::Scale || kind == EffectKind::CollisionSlide) {
    // A fraction of -1 or less would reverse or stop the motion for a constant dependency.
    if (dependency != DependencyType::Numeric && dependency != DependencyType::Time) {
      const int p = params_per_block();
      for (int b = 0; b < blocks(); ++b) require(values[b * p] > -1.0, what + ": fraction must be > -1");
    }
  }
}

nlohmann::json Effect::to_json() const {
  nlohmann::json j;
  j["effect"] = effect_name(kind);
  j["target"] = target_name(target);
  if (kind == EffectKind::Term) {
    j["channel"] = channel_name(channel);
    j["form"] = form_name(form);
    j["component"] = component_name(component);
    if (numeric_like(dependency)) j["shape"] = shape_name(shape);
    if (numeric_like(dependency) && shape != Shape::Linear) j["knot"] = knot;
    if (dependency == DependencyType::Expression) {
      j["expr"] = expr;
      j["parameters"] = parameters;
    }
    const std::string named = named_as();
    if (!named.empty()) j["named_as"] = named;
  }
  nlohmann::json acts = nlohmann::json::array();
  for (int a = 0; a < kNumMoveActions; ++a)
    if ((actions_mask >> a) & 1u) acts.push_back(action_name(static_cast<Action>(a)));
  j["actions"] = acts;
  const auto dep = dependency_label(*this);
  j["depends_on"] = dep.empty() ? nlohmann::json(nullptr) : nlohmann::json(std::string(dep));
  if (dependency == DependencyType::Numeric) j["covariate_type"] = "numeric";
  if (dependency == DependencyType::Categorical) j["covariate_type"] = "categorical";
  if (dependency == DependencyType::Numeric || dependency == DependencyType::Time) j["center"] = center;
  if (has_levels(dependency)) {
    j["levels"] = levels;
    if (dependency == DependencyType::Categorical) j["match"] = match == LevelMatch::Exact ? "exact" : "contains";
  }
  const int p = params_per_block();
  j["param_names"] = param_names();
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
  j["explanation"] = explanation();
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
    if (e.kind == EffectKind::Term) {
      const std::string ch = j.value("channel", std::string());
      require(ch == "seen" || ch == "unseen" || ch == "odometry", "effect spec: a term needs \"channel\": seen, unseen or odometry");
      e.channel = ch == "seen" ? Channel::Seen : ch == "unseen" ? Channel::Unseen : Channel::Odometry;
      e.target = e.channel == Channel::Odometry ? Target::Odometry : Target::Actuation;
      const std::string form = j.value("form", std::string());
      require(form == "offset" || form == "scale" || form == "noise" || form == "mode",
              "effect spec: a term needs \"form\": offset, scale, noise or mode");
      e.form = form == "offset" ? Form::Offset : form == "scale" ? Form::Scale : form == "noise" ? Form::Noise : Form::Mode;
      const std::string comp = j.value("component", std::string("all"));
      require(comp == "x" || comp == "y" || comp == "theta" || comp == "all", "effect spec: component must be x, y, theta or all");
      e.component = comp == "x" ? 0 : comp == "y" ? 1 : comp == "theta" ? 2 : -1;
      const std::string shape = j.value("shape", std::string("linear"));
      require(shape == "linear" || shape == "step" || shape == "hinge", "effect spec: shape must be linear, step or hinge");
      e.shape = shape == "linear" ? Shape::Linear : shape == "step" ? Shape::Step : Shape::Hinge;
      e.knot = j.value("knot", 0.0);
      if (j.contains("expr")) {
        require(j["expr"].is_string(), "effect spec: expr must be a string");
        e.expr = j["expr"].get<std::string>();
        require(j.contains("parameters") && j["parameters"].is_array(), "effect spec: an expr needs \"parameters\": [names]");
        e.parameters = j["parameters"].get<std::vector<std::string>>();
      }
    }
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
    if (!e.expr.empty()) e.dependency = DependencyType::Expression;
    else if (dep.empty()) e.dependency = DependencyType::None;
    else if (dep == "previous_action") e.dependency = DependencyType::PreviousAction;
    else if (dep == "heading") e.dependency = DependencyType::Heading;
    else if (dep == "time") e.dependency = DependencyType::Time;
    else if (dep == "collided") e.dependency = DependencyType::Collided;
    else if (dep == "action_x_previous") e.dependency = DependencyType::ActionPrevious;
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
    if (e.dependency == DependencyType::ActionPrevious && e.levels.empty())
      for (int a = 0; a < kNumMoveActions; ++a)
        if ((e.actions_mask >> a) & 1u)
          for (const char* prev : {"start", "forward", "turn_left", "turn_right"})
            e.levels.push_back(std::string(action_name(static_cast<Action>(a))) + " after " + prev);
    const std::string match = j.value("match", std::string("contains"));
    require(match == "exact" || match == "contains", "effect spec: match must be exact or contains");
    e.match = match == "exact" ? LevelMatch::Exact : LevelMatch::Contains;
    const int p = e.params_per_block();
    if (j.contains("values")) {
      // Older odometry_drift files hold the three walk stds only: no white noise.
      const bool walk_only = e.kind == EffectKind::OdometryDrift;
      for (const auto& row : j["values"]) {
        require(row.is_array() && (static_cast<int>(row.size()) == p || (walk_only && row.size() == 3)),
                "effect spec: each values row needs " + std::to_string(p) + " numbers");
        for (const auto& v : row) e.values.push_back(v.get<double>());
        for (size_t k = row.size(); k < static_cast<size_t>(p); ++k) e.values.push_back(0.0);
      }
      if (j.contains("intervals_95"))
        for (const auto& row : j["intervals_95"]) {
          for (const auto& iv : row) {
            e.intervals.push_back(iv.at(0).get<double>());
            e.intervals.push_back(iv.at(1).get<double>());
          }
          for (size_t k = row.size(); k < static_cast<size_t>(p) && row.size() == 3; ++k) e.intervals.insert(e.intervals.end(), {0.0, 0.0});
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
