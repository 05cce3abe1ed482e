#pragma once
// Named physical effects that modify a motion model's per-action mixtures. One definition serves sampling (the
// simulator, `calib simulate`) and likelihood (calib diagnose/fit), see BoundModel::contribute in bound_model.cpp.
#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "server/motion/action.h"

namespace ans::motion {

enum class EffectKind : uint8_t {
  Slip,            // true motion x (1 + f(covariate)); the encoders do not see it
  Gain,            // true motion x (1 + f(covariate)); the encoders see it
  NoiseScale,      // noise standard deviation x exp(f(covariate))
  Backlash,        // true motion x (1 + f(previous action)); the encoders do not see it
  OdometryDrift,   // odometry error += per-episode random walk, stds (x, y, theta) per step
  Slope,           // true motion += world-frame drift (dx, dy) rotated into the robot frame by the heading
  CollisionSlide,  // on collided steps: true motion x (1 + fraction), noise x exp(log_scale); encoders do not see it
  Bias,            // constant offset (x, y, theta) of the increment or of the odometry error
  Scale,           // actuation x (1 + f); odometry error += f x wheel motion (odometry scale error)
  Mixture,         // an extra mixture component (weight, mean, covariance) in the nominal space
  Term,            // a point of the effect grammar: channel x form x component x dependence (below)
};
inline constexpr int kNumEffectKinds = 11;

enum class Target : uint8_t { Actuation, Odometry };

// The effect grammar (EffectKind::Term). Channel: where the change happens. Seen: the drive moves differently and
// the encoders measure it (odometry follows the truth). Unseen: the base moves differently from what the wheels
// report (the odometry reports the wheel motion, so the odometry error moves by minus the change). Odometry: only
// the measurement changes.
enum class Channel : uint8_t { Seen, Unseen, Odometry };
// Form: offset (adds f to the component), scale (component x (1 + f); on the odometry channel an encoder scale
// error: error += f x wheel motion), noise (seen / odometry: noise sd x exp(f); unseen: an extra noise of sd |f|
// the encoders do not see); mode (unseen only: on a fraction w of the steps an extra kick the encoders do not see,
// of sd r times the action's base sd per component: a bump, a seam; parameters w, r).
enum class Form : uint8_t { Offset, Scale, Noise, Mode };
// How a numeric (or time) dependence shapes f: linear a + b (c - center); step: a below the knot, b from it on;
// hinge: a + b min(c - knot, 0) + d max(c - knot, 0) (a slope change: thresholds that ramp, saturation).
enum class Shape : uint8_t { Linear, Step, Hinge };

// What the effect's parameters vary with. ActionPrevious: one level per (action, previous action) pair, written
// "turn_left after turn_right" (Term only).
// Expression: a user-defined value (expression.h) over covariates and the effect's named parameters (Term only).
enum class DependencyType : uint8_t { None, Numeric, Categorical, PreviousAction, Heading, Time, Collided, ActionPrevious, Expression };

enum class LevelMatch : uint8_t { Exact, Contains };  // Contains: a level matches a value that contains it

std::string_view effect_name(EffectKind k);
EffectKind parse_effect_kind(std::string_view name);  // throws ans::Error
std::string_view target_name(Target t);
std::string_view explanation(EffectKind k);  // one sentence of physics
std::string_view channel_name(Channel c);
std::string_view form_name(Form f);
std::string_view shape_name(Shape s);
std::string_view component_name(int component);  // 0 x, 1 y, 2 theta, -1 all
// Parameters per block of a named kind (a block = one categorical level, or the single numeric/constant block);
// Effect::params_per_block() also covers Term.
int params_per_block(EffectKind k);
std::vector<std::string> param_names(EffectKind k);
// Whether the encoders measure the motion change (false: the odometry error moves by minus the change).
bool seen_by_odometry(EffectKind k);
// An ActionPrevious level "turn_left after turn_right" -> action index and previous (3 = start); false if malformed.
bool parse_action_previous(const std::string& level, int& action, int& previous);

struct Effect {
  EffectKind kind = EffectKind::Bias;
  Target target = Target::Actuation;
  uint8_t actions_mask = 0b111;  // bit index_of(Action)
  DependencyType dependency = DependencyType::None;
  std::string depends_on;  // covariate column name (Numeric/Categorical), else implied by the type
  double center = 0.0;     // Numeric/Time: f = values * (c - center)
  std::vector<std::string> levels;  // Categorical/PreviousAction: one block of values per level
  LevelMatch match = LevelMatch::Contains;
  std::vector<double> values;     // blocks x params_per_block, row-major
  std::vector<double> intervals;  // optional, same shape x 2 (lo, hi): 95% intervals from the fit
  std::string note;               // free text (e.g. why it was added)
  // Term only.
  Channel channel = Channel::Seen;
  Form form = Form::Offset;
  int component = 0;  // 0 x, 1 y, 2 theta; -1 all three (scale and noise)
  Shape shape = Shape::Linear;
  double knot = 0.0;  // Step / Hinge, in the covariate's units
  std::string expr;                     // Expression: e.g. "a * payload_kg^2"
  std::vector<std::string> parameters;  // Expression: the fitted names in it, one value each

  int blocks() const;
  int params_per_block() const;
  std::vector<std::string> param_names() const;
  // The named kind this grammar point is ("slip", "gain", "backlash", ...), or "" when it has no older name.
  std::string named_as() const;
  std::string explanation() const;  // one sentence of physics for this effect
  bool applies_to(Action a) const { return is_move(a) && (actions_mask >> index_of(a)) & 1u; }
  void validate() const;  // throws ans::Error naming the effect
  std::string label() const;  // "slip/actuation/forward+turn_left/floor_material"
  nlohmann::json to_json() const;
  // Accepts a diagnose candidate's `spec`; missing values default to zero (no effect) so a spec can be a template.
  static Effect from_json(const nlohmann::json& j);
};

}  // namespace ans::motion
