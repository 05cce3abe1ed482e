#pragma once
// The likelihood of a step whose true motion carries noise the encoders do not see (grammar: unseen noise). Such
// noise moves the actuation and the odometry error by the same amount with opposite signs, so the two are no longer
// independent: the noise is integrated out in closed form (it is Gaussian, the mixtures are Gaussian per pair).
#include "server/motion/gmm.h"

namespace ans::motion {

struct MixtureView {
  const Gmm3* gmm = nullptr;
  Vec3 scale{1.0, 1.0, 1.0};  // noise sd factor per component
  const Gaussian3* extra = nullptr;
  double extra_w = 0.0;
};

struct JointLogLik {
  double actuation = 0.0;  // log p(x): the actuation with the unseen noise marginalised
  double total = 0.0;      // log p(x, y)
};

// x: the actuation mapped back to the base mixture's space assuming no unseen noise; y: the odometry error likewise.
// With the unseen noise eta' (covariance V, row-major 3x3), the base variables are x - d1 * eta' and y + d2 * eta'
// (element-wise).
JointLogLik unseen_noise_log_likelihood(const MixtureView& act, const MixtureView& odo, const Vec3& x, const Vec3& y,
                                        const Vec3& d1, const Vec3& d2, const Mat3& V);

// The odometry error y given x under the same model, as a mixture (one component per pair: the odometry-drift
// filter scores it with the drift added). Returns the number of components written to out (room for 17 x 17)
// and log p(x) in log_px.
// Left uninitialised on purpose: callers keep 17 x 17 of them per step, and conditional_odometry writes each one
// it counts.
struct ConditionalComponent {
  double log_w;
  Vec3 mean;
  Mat3 cov;
};
int conditional_odometry(const MixtureView& act, const MixtureView& odo, const Vec3& x, const Vec3& d1, const Vec3& d2,
                         const Mat3& V, ConditionalComponent* out, double& log_px);

}  // namespace ans::motion
