# The motion-model calibration tool: measurement logs, simulate, compare, diagnose, fit, report.
ans_add_library(ans_calib
  SOURCES log.cpp simulate.cpp newton.cpp effect_fit.cpp base_fit.cpp unseen_em.cpp screen.cpp signature.cpp metrics.cpp diagnose.cpp refine.cpp report.cpp
  DEPS ans_motion ans_common
  PRIVATE_DEPS Eigen3::Eigen Threads::Threads)
