#include "server/motion/gmm.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <nlohmann/json.hpp>

#include "common/error.h"
#include "common/geometry.h"

namespace ans::motion {

namespace {
constexpr double kLog2Pi = 1.8378770664093453;
}

bool inverse_spd3(const Mat3& a, Mat3& inv, double& log_det) {
  Mat3 l;
  if (!cholesky3(a, l)) return false;
  log_det = log_det_from_chol3(l);
  for (int c = 0; c < 3; ++c) {
    Vec3 e{0, 0, 0};
    e[static_cast<size_t>(c)] = 1.0;
    const Vec3 z = solve_lower3(l, e);
    Vec3 v;  // back-substitute l^T v = z
    v[2] = z[2] / l[8];
    v[1] = (z[1] - l[7] * v[2]) / l[4];
    v[0] = (z[0] - l[3] * v[1] - l[6] * v[2]) / l[0];
    for (int r = 0; r < 3; ++r) inv[static_cast<size_t>(r * 3 + c)] = v[static_cast<size_t>(r)];
  }
  return true;
}

double log_det_from_chol3(const Mat3& l) { return 2.0 * std::log(l[0] * l[4] * l[8]); }

double log_sum_exp(const double* v, size_t n) {
  double m = -std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < n; ++i) m = std::max(m, v[i]);
  if (!std::isfinite(m)) return m;
  double s = 0.0;
  for (size_t i = 0; i < n; ++i) s += std::exp(v[i] - m);
  return m + std::log(s);
}

double log_sum_exp_weighted(const double* v, const double* w, size_t n) {
  double m = -std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < n; ++i)
    if (w[i] > 0.0) m = std::max(m, v[i]);
  if (!std::isfinite(m)) return m;
  double s = 0.0;
  for (size_t i = 0; i < n; ++i)
    if (w[i] > 0.0) s += w[i] * std::exp(v[i] - m);
  return m + std::log(s);
}

void Gaussian3::finalize(const std::string& what) {
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < i; ++j) {
      const double a = cov[i * 3 + j], b = cov[j * 3 + i];
      require(std::abs(a - b) <= 1e-9 * (std::abs(a) + std::abs(b)) + 1e-300, what + ": covariance is not symmetric");
    }
  for (double v : mean) require(std::isfinite(v), what + ": mean is not finite");
  require(cholesky3(cov, chol), what + ": covariance is not positive definite");
  log_norm = -0.5 * log_det_from_chol3(chol) - 1.5 * kLog2Pi;
}

double Gaussian3::mahalanobis2(const Vec3& y, double scale) const {
  const Vec3 d{(y[0] - mean[0]) / scale, (y[1] - mean[1]) / scale, (y[2] - mean[2]) / scale};
  const Vec3 z = solve_lower3(chol, d);
  return z[0] * z[0] + z[1] * z[1] + z[2] * z[2];
}

double Gaussian3::log_pdf(const Vec3& y, double scale) const {
  return log_norm - 3.0 * std::log(scale) - 0.5 * mahalanobis2(y, scale);
}

// log N(y; mean, D cov D) without the scales' log |det D| (which a mixture adds once for all its components).
double Gaussian3::log_pdf_unscaled_det(const Vec3& y, const Vec3& scale) const {
  const Vec3 d{(y[0] - mean[0]) / scale[0], (y[1] - mean[1]) / scale[1], (y[2] - mean[2]) / scale[2]};
  const Vec3 z = solve_lower3(chol, d);
  return log_norm - 0.5 * (z[0] * z[0] + z[1] * z[1] + z[2] * z[2]);
}

double Gaussian3::log_pdf(const Vec3& y, const Vec3& scale) const {
  return log_pdf_unscaled_det(y, scale) - std::log(scale[0] * scale[1] * scale[2]);
}

Vec3 Gaussian3::transform(const Vec3& z, const Vec3& scale) const {
  return {mean[0] + scale[0] * chol[0] * z[0],
          mean[1] + scale[1] * (chol[3] * z[0] + chol[4] * z[1]),
          mean[2] + scale[2] * (chol[6] * z[0] + chol[7] * z[1] + chol[8] * z[2])};
}

Vec3 Gaussian3::transform(const Vec3& z, double scale) const {
  return {mean[0] + scale * chol[0] * z[0],
          mean[1] + scale * (chol[3] * z[0] + chol[4] * z[1]),
          mean[2] + scale * (chol[6] * z[0] + chol[7] * z[1] + chol[8] * z[2])};
}

void Gmm3::finalize(const std::string& what) {
  require(!components.empty(), what + ": mixture has no components");
  require(components.size() <= 16, what + ": more than 16 mixture components");
  double total = 0.0;
  for (const auto& c : components) {
    require(std::isfinite(c.weight) && c.weight > 0.0, what + ": weights must be positive");
    total += c.weight;
  }
  for (size_t k = 0; k < components.size(); ++k) {
    components[k].weight /= total;
    components[k].finalize(what + " component " + std::to_string(k));
  }
}

double Gmm3::log_pdf(const Vec3& y, double scale, const Gaussian3* extra, double extra_w) const {
  return log_pdf(y, Vec3{scale, scale, scale}, extra, extra_w);
}

double Gmm3::log_pdf(const Vec3& y, const Vec3& scale, const Gaussian3* extra, double extra_w) const {
  // The scales' shared log determinant is added once, not per component.
  std::array<double, 17> terms, weights;
  const double keep = extra ? 1.0 - extra_w : 1.0;
  size_t n = 0;
  for (const auto& c : components) {
    weights[n] = c.weight * keep;
    terms[n++] = c.log_pdf_unscaled_det(y, scale);
  }
  if (extra && extra_w > 0.0) {
    weights[n] = extra_w;
    terms[n++] = extra->log_pdf_unscaled_det(y, scale);
  }
  return log_sum_exp_weighted(terms.data(), weights.data(), n) - std::log(std::abs(scale[0] * scale[1] * scale[2]));
}

size_t Gmm3::draw_component(Rng& rng, double extra_w) const {
  double u = std::uniform_real_distribution<double>(0.0, 1.0)(rng);
  if (u < extra_w) return components.size();
  u = (u - extra_w) / (1.0 - extra_w);
  for (size_t k = 0; k + 1 < components.size(); ++k) {
    if (u < components[k].weight) return k;
    u -= components[k].weight;
  }
  return components.size() - 1;
}

Vec3 Gmm3::mean() const {
  Vec3 m{};
  for (const auto& c : components)
    for (int i = 0; i < 3; ++i) m[i] += c.weight * c.mean[i];
  return m;
}

Mat3 Gmm3::covariance() const {
  const Vec3 m = mean();
  Mat3 s{};
  for (const auto& c : components)
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        s[i * 3 + j] += c.weight * (c.cov[i * 3 + j] + (c.mean[i] - m[i]) * (c.mean[j] - m[j]));
  return s;
}

nlohmann::json Gmm3::to_json() const {
  nlohmann::json w = nlohmann::json::array(), mu = nlohmann::json::array(), cv = nlohmann::json::array();
  for (const auto& c : components) {
    w.push_back(c.weight);
    mu.push_back({c.mean[0], c.mean[1], c.mean[2]});
    nlohmann::json m = nlohmann::json::array();
    for (int i = 0; i < 3; ++i) m.push_back({c.cov[i * 3], c.cov[i * 3 + 1], c.cov[i * 3 + 2]});
    cv.push_back(m);
  }
  return {{"weights", w}, {"means", mu}, {"covariances", cv}};
}

Gmm3 Gmm3::from_json(const nlohmann::json& j, const std::string& what) {
  require(j.is_object(), what + ": expected an object with weights, means, covariances");
  for (const char* key : {"weights", "means", "covariances"})
    require(j.contains(key) && j[key].is_array(), what + ": missing array '" + key + "'");
  const auto& w = j["weights"];
  const auto& mu = j["means"];
  const auto& cv = j["covariances"];
  require(w.size() == mu.size() && w.size() == cv.size(), what + ": weights, means, covariances differ in length");
  Gmm3 g;
  try {
    for (size_t k = 0; k < w.size(); ++k) {
      Gaussian3 c;
      c.weight = w[k].get<double>();
      require(mu[k].size() == 3 && cv[k].size() == 3, what + ": means must be 3-vectors, covariances 3x3");
      for (int i = 0; i < 3; ++i) {
        c.mean[i] = mu[k][i].get<double>();
        require(cv[k][i].size() == 3, what + ": covariances must be 3x3");
        for (int jj = 0; jj < 3; ++jj) c.cov[i * 3 + jj] = cv[k][i][jj].get<double>();
      }
      g.components.push_back(c);
    }
  } catch (const nlohmann::json::exception& e) {
    throw Error(what + ": " + e.what());
  }
  g.finalize(what);
  return g;
}

}  // namespace ans::motion
