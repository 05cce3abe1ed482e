#pragma once
// Fitting one effect's parameters by maximum likelihood under the model's own likelihood (the same definition
// the simulator samples from): Newton steps with finite-difference derivatives per level block, EM for mixtures,
// a filtered likelihood for odometry drift. Intervals come from the observed Fisher information.
#include <vector>

#include "calib/log.h"
#include "server/motion/bound_model.h"

namespace ans::calib {

// One split of the data (train or held-out): steps in episode order with their contexts.
struct StepSet {
  const MeasurementLog* log = nullptr;
  std::vector<Step> steps;
  std::vector<motion::StepContext> contexts;
  size_t size() const { return steps.size(); }
};
StepSet make_step_set(const MeasurementLog& log, const std::vector<bool>& use_episode);

// Per-step total log-likelihood (actuation + odometry), episodes in order (odometry drift is sequential).
std::vector<double> step_log_likelihoods(const motion::BoundModel& b, const StepSet& d);
// Sum of per-step log-likelihoods over `subset` (all steps when the model has drift).
double sum_log_likelihood(const motion::BoundModel& b, const StepSet& d, const std::vector<int>& subset);

struct FittedEffect {
  motion::Effect effect;       // values and 95% intervals filled in
  double delta_ll = 0.0;       // train log-likelihood gain over the model without it
  int num_params = 0;          // fitted parameters (levels with too few steps are left at zero)
  std::vector<int> affected;   // train steps it applies to
};

// Fits `effect` appended to `base` on `train`; base_ll = step_log_likelihoods(base bound, train).
// warm_start: start from effect.values instead of zero.
FittedEffect fit_effect(const motion::MotionModel& base, motion::Effect effect, const StepSet& train,
                        const std::vector<double>& base_ll, bool warm_start = false);

}  // namespace ans::calib

namespace ans::calib {

// One coordinate-ascent sweep: each effect of `model` from `first` on refitted given all the others (warm start).
// Returns the fits in that order.
std::vector<FittedEffect> refit_sweep(motion::MotionModel& model, size_t first, const StepSet& train);

struct FitReport {
  motion::MotionModel model;        // base + the added effects, fitted
  std::vector<FittedEffect> fits;   // one per added effect (after the last sweep)
};

// `calib fit`: adds the effects one by one, each fitted given the ones before, then refits each given all the
// others (coordinate ascent, `sweeps` passes).
FitReport fit_model(const motion::MotionModel& base, const std::vector<motion::Effect>& adds, const StepSet& train,
                    int sweeps = 2);

}  // namespace ans::calib
