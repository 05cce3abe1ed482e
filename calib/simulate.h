#pragma once
// Replays a log's actions, covariates, times, collision flags and start poses through a motion model.
#include <cstdint>

#include "calib/log.h"
#include "server/motion/model.h"

namespace ans::calib {

// Same rows and columns as `like`, with true and odometry poses drawn from the model (one RNG stream per episode).
MeasurementLog simulate(const motion::MotionModel& model, const MeasurementLog& like, uint64_t seed);

}  // namespace ans::calib
