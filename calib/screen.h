#pragma once
// Screening the effect grammar with score tests: the derivative of every step's log-likelihood along each
// elementary change (channel x form x component) is taken once, by finite differences through the model's own
// likelihood; any dependence is a basis over steps, so a candidate's likely gain is one Newton step's prediction,
// 1/2 g^T (-H)^-1 g, without fitting it. A constant change (none, or per level) also counts what the best of a few
// far sizes gains: a sharp base component makes the likelihood flat at zero. The best ones are then fitted in full
// (diagnose.cpp).
#include <vector>

#include "calib/effect_fit.h"

namespace ans::calib {

struct ScreenedCandidate {
  motion::Effect effect;      // a template: values zero, knot chosen for step / hinge shapes
  double approx_gain = 0.0;   // predicted train log-likelihood gain
  int num_params = 0;         // including a fitted knot
  double approx_bic = 0.0;    // num_params ln n - 2 approx_gain
};

struct ScreenOptions {
  int knots = 7;               // candidate knots for step / hinge shapes (quantiles 15 % .. 85 %)
  int min_block_steps = 8;
};

// A heading scale is searched on the turns only: a forward step's heading change is about zero, so scaling it
// changes its spread, not its mean (such a "mean change" won over a hidden extra mode of forward steps).
inline bool heading_scale_on_forward(motion::Form form, int component, uint8_t actions_mask) {
  return form == motion::Form::Scale && component == 2 && (actions_mask & 1u) != 0;
}

// Every grammar candidate for these data, best first by approx_bic.
std::vector<ScreenedCandidate> screen_grammar(const motion::MotionModel& model, const StepSet& train,
                                              const ScreenOptions& opt = {});

}  // namespace ans::calib
