#pragma once
// `calib fit --refit-base`: the base mixtures of a new robot from its own logs. Per action, the actuation (true
// increment) and the odometry error are fitted as full-covariance Gaussian mixtures by EM; the number of
// components (1..max) is chosen by held-out likelihood over episode folds, as the paper chose LoCoBot's six
// mixtures by cross-validation. With effects in the model, the mixtures are fitted in the effects' nominal space.
// Where the actuation and the odometry error covary negatively (motion the encoders did not see), minus their
// cross-covariance becomes the action's unseen covariance (ActionModel::unseen_cov), so the pair keeps it.
#include <string>
#include <vector>

#include "calib/effect_fit.h"

namespace ans::calib {

struct BaseFitOptions {
  int max_components = 4;
  int folds = 5;
  int min_steps_per_component = 60;  // fewer steps: fewer components
  uint64_t seed = 1;
  bool unseen_noise = true;  // estimate the unseen covariance (else it is left as it was)
  void validate() const;
};

struct BaseFitReport {
  motion::MotionModel model;
  // Per action and part ("forward actuation", ...): the held-out log-likelihood per step for 1..max components.
  struct Choice {
    std::string what;
    std::vector<double> heldout_ll_per_step;
    int chosen = 1;
    size_t steps = 0;
  };
  std::vector<Choice> choices;
};

BaseFitReport refit_base(const motion::MotionModel& model, const StepSet& data, const BaseFitOptions& opt = {});

// EM for one mixture on points (deterministic given seed); components <= points / 10.
motion::Gmm3 fit_gmm(const std::vector<motion::Vec3>& points, int components, uint64_t seed);

}  // namespace ans::calib
