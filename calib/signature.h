#pragma once
// Which channel a change of motion is in, with its evidence. The same change fitted in each channel (seen by the
// encoders, unseen by them, odometry only) and the residual signature per level: an unseen change shows up with
// opposite signs in the actuation residual and the odometry-error residual of the same step, a seen one in the
// actuation only, a sensor one in the odometry only.
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "calib/effect_fit.h"

namespace ans::calib {

struct ChannelEvidence {
  std::string effect;                 // label of the effect examined
  std::string chosen;                 // seen, unseen or odometry ("" for named effects without a channel)
  std::string switched_from;          // the best candidate's label when the signature chose another channel
  double delta_ll[3] = {0, 0, 0};     // train log-likelihood gain of the same change in seen, unseen, odometry
  FittedEffect fits[3];               // the same change fitted in each channel (Term only)
  int component = 0;                  // the component whose residuals are shown
  struct Level {
    std::string level;
    int steps = 0;
    double actuation_residual = 0.0;  // mean of (true - expected) increment, m or rad
    double odometry_residual = 0.0;   // mean of (odometry error - expected), m or rad
  };
  std::vector<Level> levels;
  std::string summary;                // one sentence
  nlohmann::json to_json() const;
};

// `effect` is fitted (values set) and appended to nothing: model is the model without it.
ChannelEvidence channel_evidence(const motion::MotionModel& model, const motion::Effect& effect, const StepSet& train);

}  // namespace ans::calib
