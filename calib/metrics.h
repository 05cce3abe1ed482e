#pragma once
// `calib compare`: how a model (as given) explains measured steps.
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "calib/effect_fit.h"

namespace ans::calib {

// RMS open-loop error over all L-step segments within episodes: the model's mean increments composed from the
// segment's true start, against the true relative pose. (translation m, rotation rad)
struct DriftError {
  int steps = 0;
  double translation_m = 0.0, rotation_rad = 0.0, path_m = 0.0;  // path_m: mean true path length of a segment
  double odometry_translation_m = 0.0, odometry_rotation_rad = 0.0;  // measured odometry against truth
  size_t segments = 0;
};
std::vector<DriftError> open_loop_errors(const motion::BoundModel& b, const StepSet& d, const std::vector<int>& lengths);

// NLL, errors per action and component, calibration, drift over 1/10/50 steps, residual means by covariate.
nlohmann::json compare_metrics(const motion::BoundModel& b, const StepSet& d);

}  // namespace ans::calib
