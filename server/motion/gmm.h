#pragma once
#include <cmath>
// A Gaussian mixture over a planar increment (x forward m, y left m, theta ccw rad) with full covariances.
// Evaluation and sampling never allocate; the Cholesky factors are computed once by finalize().
#include <array>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "common/rng.h"

namespace ans::motion {

using Vec3 = std::array<double, 3>;
using Mat3 = std::array<double, 9>;  // row-major

struct Gaussian3 {
  double weight = 1.0;
  Vec3 mean{};
  Mat3 cov{};
  // Derived by finalize(): lower Cholesky factor of cov and log(1/sqrt((2 pi)^3 det cov)).
  Mat3 chol{};
  double log_norm = 0.0;

  void finalize(const std::string& what);  // throws ans::Error when cov is not symmetric positive definite
  // Squared Mahalanobis distance of (y - mean) under cov scaled by scale^2.
  double mahalanobis2(const Vec3& y, double scale) const;
  // log N(y; mean, scale^2 cov).
  double log_pdf(const Vec3& y, double scale) const;
  // log N(y; mean, D cov D) with D = diag(scale): a noise scale per component.
  double log_pdf(const Vec3& y, const Vec3& scale) const;
  // The same without - log |scale_0 scale_1 scale_2|.
  double log_pdf_unscaled_det(const Vec3& y, const Vec3& scale) const;
  // mean + scale * chol * z for standard normal z.
  Vec3 transform(const Vec3& z, double scale) const;
  Vec3 transform(const Vec3& z, const Vec3& scale) const;
};

class Gmm3 {
 public:
  std::vector<Gaussian3> components;

  void finalize(const std::string& what);  // normalises weights, factors covariances; throws ans::Error
  // log sum_k w_k N(y; mu_k, scale^2 Sigma_k), optionally mixed with one extra component of weight extra_w.
  double log_pdf(const Vec3& y, double scale, const Gaussian3* extra = nullptr, double extra_w = 0.0) const;
  double log_pdf(const Vec3& y, const Vec3& scale, const Gaussian3* extra = nullptr, double extra_w = 0.0) const;
  // Index of a component drawn by weight (extra component = components.size()).
  size_t draw_component(Rng& rng, double extra_w = 0.0) const;
  Vec3 mean() const;
  Mat3 covariance() const;  // moment-matched

  nlohmann::json to_json() const;
  static Gmm3 from_json(const nlohmann::json& j, const std::string& what);
};

// Small dense helpers shared with calib.
// Inline: the likelihoods call them per step and per mixture component.
// Lower factor; false when not positive definite.
inline bool cholesky3(const Mat3& a, Mat3& l) {
  l = {};
  for (size_t i = 0; i < 3; ++i) {
    for (size_t j = 0; j <= i; ++j) {
      double s = a[i * 3 + j];
      for (size_t k = 0; k < j; ++k) s -= l[i * 3 + k] * l[j * 3 + k];
      if (i == j) {
        if (!(s > 0.0)) return false;
        l[i * 3 + i] = std::sqrt(s);
      } else {
        l[i * 3 + j] = s / l[j * 3 + j];
      }
    }
  }
  return true;
}
// l x = b
inline Vec3 solve_lower3(const Mat3& l, const Vec3& b) {
  Vec3 x;
  x[0] = b[0] / l[0];
  x[1] = (b[1] - l[3] * x[0]) / l[4];
  x[2] = (b[2] - l[6] * x[0] - l[7] * x[1]) / l[8];
  return x;
}
double log_det_from_chol3(const Mat3& l);
// Inverse and log determinant of a symmetric positive definite matrix; false when it is not positive definite.
bool inverse_spd3(const Mat3& a, Mat3& inv, double& log_det);
double log_sum_exp(const double* v, size_t n);
// log sum_i w_i exp(v_i) for weights w_i >= 0 (a zero weight drops its term): one log for the whole sum, where
// log_sum_exp of v_i + log w_i would take one per term.
double log_sum_exp_weighted(const double* v, const double* w, size_t n);

}  // namespace ans::motion
