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
};
inline constexpr int kNumEffectKinds = 10;

enum class Target : uint8_t { Actuation, Odometry };

// What the effect's parameters vary with.
enum class DependencyType : uint8_t { None, Numeric, Categorical, PreviousAction, Heading, Time, Collided };

enum class LevelMatch : uint8_t { Exact, Contains };  // Contains: a level matches a value that contains it

std::string_view effect_name(EffectKind k);
EffectKind parse_effect_kind(std::string_view name);  // throws ans::Error
std::string_view target_name(Target t);
std::string_view explanation(EffectKind k);  // one sentence of physics
// Parameters per block (a block = one categorical level, or the single numeric/constant block).
int params_per_block(EffectKind k);
std::vector<std::string> param_names(EffectKind k);
// Whether the encoders measure the motion change (false: the odometry error moves by minus the change).
bool seen_by_odometry(EffectKind k);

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

  int blocks() const;
  bool applies_to(Action a) const { return is_move(a) && (actions_mask >> index_of(a)) & 1u; }
  void validate() const;  // throws ans::Error naming the effect
  std::string label() const;  // "slip/actuation/forward+turn_left/floor_material"
  nlohmann::json to_json() const;
  // Accepts a diagnose candidate's `spec`; missing values default to zero (no effect) so a spec can be a template.
  static Effect from_json(const nlohmann::json& j);
};

}  // namespace ans::motion
