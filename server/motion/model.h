#pragma once
// The physical motion model: per action, the actuation (true increment in the robot frame: x forward m, y left m,
// theta ccw rad) and the odometry error (odometry increment minus true increment) as Gaussian mixtures, plus named
// effects. The same JSON file is loaded by the simulator and written by `ans calib fit`.
#include <array>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "server/motion/action.h"
#include "server/motion/effect.h"
#include "server/motion/gmm.h"

namespace ans::motion {

struct ActionModel {
  Vec3 command{};  // the ideal increment (0.25 m forward, +-10 deg), used when noise is off
  Gmm3 actuation;  // true increment
  Gmm3 odometry;   // odometry increment - true increment (theta wrapped)
  // The part of the motion noise the encoders do not see (ground scatter): added to the true increment after the
  // actuation mixture, so it moves the odometry error the opposite way. Zero in the paper's model; `calib fit
  // --refit-base` estimates it from the actuation / odometry-error covariance. Symmetric positive semi-definite.
  Mat3 unseen_cov{};
  // Steps of this action the mixtures were fitted on (`calib fit --refit-base` writes it); 0 = taken as exact (the
  // built-in models). `calib diagnose` weighs a candidate against the base's own sampling error with it.
  int fitted_on_steps = 0;
};

class BoundModel;
struct CovariateSchema;
struct BindOptions;

class MotionModel {
 public:
  std::string name = "unnamed";
  std::array<ActionModel, kNumMoveActions> actions;
  std::vector<Effect> effects;

  const ActionModel& action(Action a) const { return actions[static_cast<size_t>(index_of(a))]; }

  static MotionModel load(const std::filesystem::path& path);  // .json or .json.gz; errors name the file
  // "locobot" (the paper's six LoCoBot mixtures, compiled in) or "ideal" (tiny isotropic noise, no bias).
  static MotionModel builtin(std::string_view name);
  // A file path, or a built-in name when no such file exists.
  static MotionModel resolve(const std::string& path_or_name);
  static MotionModel from_json(const nlohmann::json& j, const std::string& what);
  nlohmann::json to_json() const;
  void save(const std::filesystem::path& path) const;
  void validate() const;  // throws ans::Error

  // Resolves covariate names and levels to indices once, for the allocation-free step API.
  BoundModel bind(const CovariateSchema& schema, const BindOptions& options) const;
  BoundModel bind(const CovariateSchema& schema) const;
};

// The paper's six mixtures converted from the reference code's stored convention (x, y, theta_deg) applied as
// (x, -y, -theta) into this library's counter-clockwise frame: used by builtin("locobot").
MotionModel locobot_model();

}  // namespace ans::motion
