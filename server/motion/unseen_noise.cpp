#include "server/motion/unseen_noise.h"

#include <cmath>

namespace ans::motion {

namespace {

constexpr double kLog2Pi = 1.8378770664093453;

struct Prepared {
  double log_w = 0.0;
  Vec3 mean{};
  Mat3 cov{};  // scaled
};

int prepare(const MixtureView& m, Prepared* out) {
  int n = 0;
  const double keep = m.extra ? 1.0 - m.extra_w : 1.0;
  const auto add = [&](const Gaussian3& g, double w) {
    Prepared& p = out[n];
    p.log_w = std::log(w);
    p.mean = g.mean;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) p.cov[static_cast<size_t>(i * 3 + j)] = g.cov[static_cast<size_t>(i * 3 + j)] * m.scale[static_cast<size_t>(i)] * m.scale[static_cast<size_t>(j)];
    Mat3 l;
    if (cholesky3(p.cov, l)) ++n;  // a component that is not positive definite after scaling is left out
  };
  for (const auto& g : m.gmm->components) add(g, g.weight * keep);
  if (m.extra && m.extra_w > 0.0) add(*m.extra, m.extra_w);
  return n;
}

double quad(const Mat3& P, const Vec3& d) {
  double s = 0.0;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) s += d[static_cast<size_t>(i)] * P[static_cast<size_t>(i * 3 + j)] * d[static_cast<size_t>(j)];
  return s;
}

// log N(v; 0, C) for a 6-D symmetric C through its Cholesky factor; false when C is not positive definite.
bool log_gauss6(const double* C, const double* v, double& out) {
  double L[36] = {};
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j <= i; ++j) {
      double s = C[i * 6 + j];
      for (int k = 0; k < j; ++k) s -= L[i * 6 + k] * L[j * 6 + k];
      if (i == j) {
        if (!(s > 0.0)) return false;
        L[i * 6 + i] = std::sqrt(s);
      } else {
        L[i * 6 + j] = s / L[j * 6 + j];
      }
    }
  double z[6], m2 = 0.0, ld = 0.0;
  for (int i = 0; i < 6; ++i) {
    double s = v[i];
    for (int k = 0; k < i; ++k) s -= L[i * 6 + k] * z[k];
    z[i] = s / L[i * 6 + i];
    m2 += z[i] * z[i];
    ld += 2.0 * std::log(L[i * 6 + i]);
  }
  out = -0.5 * m2 - 0.5 * ld - 3.0 * kLog2Pi;
  return true;
}

}  // namespace

// The pair (x, y) = (u0 + d1 eta', e0 - d2 eta') is Gaussian per pair of components: covariance
// [[Ca + D1 V D1, -D1 V D2], [-D2 V D1, Cb + D2 V D2]]. Factored in 6-D directly, which stays well conditioned
// when either mixture's covariance is small next to the unseen noise.
JointLogLik unseen_noise_log_likelihood(const MixtureView& act, const MixtureView& odo, const Vec3& x, const Vec3& y,
                                        const Vec3& d1, const Vec3& d2, const Mat3& V) {
  Prepared pa[17], pb[17];
  const int na = prepare(act, pa), nb = prepare(odo, pb);
  JointLogLik r{-1e12, -1e12};
  if (na == 0 || nb == 0) return r;
  double marg[17], joint[17 * 17];
  int nj = 0, nm = 0;
  for (int a = 0; a < na; ++a) {
    Mat3 c = pa[a].cov, ci;
    for (size_t i = 0; i < 3; ++i)
      for (size_t k = 0; k < 3; ++k) c[i * 3 + k] += d1[i] * d1[k] * V[i * 3 + k];
    double ld;
    Vec3 da;
    for (int i = 0; i < 3; ++i) da[static_cast<size_t>(i)] = x[static_cast<size_t>(i)] - pa[a].mean[static_cast<size_t>(i)];
    if (inverse_spd3(c, ci, ld)) marg[nm++] = pa[a].log_w - 0.5 * ld - 1.5 * kLog2Pi - 0.5 * quad(ci, da);
    for (int b = 0; b < nb; ++b) {
      double C[36] = {}, v[6];
      for (int i = 0; i < 3; ++i) {
        const size_t si = static_cast<size_t>(i);
        v[i] = da[si];
        v[3 + i] = y[si] - pb[b].mean[si];
        for (int j = 0; j < 3; ++j) {
          const size_t sj = static_cast<size_t>(j), k = static_cast<size_t>(i * 3 + j);
          C[i * 6 + j] = c[k];
          C[(3 + i) * 6 + 3 + j] = pb[b].cov[k] + d2[si] * d2[sj] * V[k];
          C[i * 6 + 3 + j] = -d1[si] * d2[sj] * V[k];
          C[(3 + j) * 6 + i] = C[i * 6 + 3 + j];
        }
      }
      double l;
      if (log_gauss6(C, v, l)) joint[nj++] = pa[a].log_w + pb[b].log_w + l;
    }
  }
  if (nj == 0 || nm == 0) return r;
  r.actuation = log_sum_exp(marg, static_cast<size_t>(nm));
  r.total = log_sum_exp(joint, static_cast<size_t>(nj));
  return r;
}

int conditional_odometry(const MixtureView& act, const MixtureView& odo, const Vec3& x, const Vec3& d1, const Vec3& d2,
                         const Mat3& V, ConditionalComponent* out, double& log_px) {
  Prepared pa[17], pb[17];
  const int na = prepare(act, pa), nb = prepare(odo, pb);
  double marg[17];
  Mat3 mi[17];
  Vec3 da[17];
  int ok[17];
  int nm = 0;
  for (int a = 0; a < na; ++a) {
    Mat3 c = pa[a].cov;
    for (size_t i = 0; i < 3; ++i)
      for (size_t k = 0; k < 3; ++k) c[i * 3 + k] += d1[i] * d1[k] * V[i * 3 + k];
    double ld;
    for (size_t i = 0; i < 3; ++i) da[a][i] = x[i] - pa[a].mean[i];
    ok[a] = inverse_spd3(c, mi[a], ld);
    marg[a] = ok[a] ? pa[a].log_w - 0.5 * ld - 1.5 * kLog2Pi - 0.5 * quad(mi[a], da[a]) : -1e300;
    nm += ok[a];
  }
  log_px = nm ? log_sum_exp(marg, static_cast<size_t>(na)) : -1e12;
  int n = 0;
  for (int a = 0; a < na; ++a) {
    if (!ok[a]) continue;
    // X = cov(x, y) = -D1 V D2; y | x: mean + X^T M^-1 (x - mean_a), cov S_y - X^T M^-1 X.
    Mat3 X, XtMi{};
    for (size_t i = 0; i < 3; ++i)
      for (size_t k = 0; k < 3; ++k) X[i * 3 + k] = -d1[i] * V[i * 3 + k] * d2[k];
    for (size_t i = 0; i < 3; ++i)
      for (size_t k = 0; k < 3; ++k)
        for (size_t j = 0; j < 3; ++j) XtMi[i * 3 + k] += X[j * 3 + i] * mi[a][j * 3 + k];
    Vec3 shift{};
    Mat3 reduce{};
    for (size_t i = 0; i < 3; ++i)
      for (size_t k = 0; k < 3; ++k) {
        shift[i] += XtMi[i * 3 + k] * da[a][k];
        for (size_t j = 0; j < 3; ++j) reduce[i * 3 + k] += XtMi[i * 3 + j] * X[j * 3 + k];
      }
    for (int b = 0; b < nb; ++b) {
      ConditionalComponent& c = out[n++];
      c.log_w = marg[a] - log_px + pb[b].log_w;
      for (size_t i = 0; i < 3; ++i) {
        c.mean[i] = pb[b].mean[i] + shift[i];
        for (size_t k = 0; k < 3; ++k)
          c.cov[i * 3 + k] = pb[b].cov[i * 3 + k] + d2[i] * d2[k] * V[i * 3 + k] - 0.5 * (reduce[i * 3 + k] + reduce[k * 3 + i]);
      }
    }
  }
  return n;
}

}  // namespace ans::motion
