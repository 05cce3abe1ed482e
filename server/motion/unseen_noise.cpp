#include "server/motion/unseen_noise.h"

#include <cmath>

namespace ans::motion {

namespace {

constexpr double kLog2Pi = 1.8378770664093453;

struct Prepared {  // uninitialised: prepare() writes each one it counts
  double w;
  Vec3 mean;
  Mat3 cov;  // scaled
};

int prepare(const MixtureView& m, Prepared* out) {
  // The scaled covariance S C S is positive definite exactly when every scale is non-zero (C was checked when the
  // model was loaded); a component scaled to nothing is left out.
  for (const double s : m.scale)
    if (!(std::abs(s) > 0.0) || !std::isfinite(s)) return 0;
  int n = 0;
  const double keep = m.extra ? 1.0 - m.extra_w : 1.0;
  const auto add = [&](const Gaussian3& g, double w) {
    if (!(w > 0.0)) return;
    Prepared& p = out[n++];
    p.w = w;
    p.mean = g.mean;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) p.cov[static_cast<size_t>(i * 3 + j)] = g.cov[static_cast<size_t>(i * 3 + j)] * m.scale[static_cast<size_t>(i)] * m.scale[static_cast<size_t>(j)];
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

// The actuation block of one component a: A = Ca + D1 V D1 = L L^T. With the cross block B = -D1 V D2, the 6-D
// Cholesky factor of [[A, B], [B^T, D]] is [[L, 0], [W^T, chol(D - W^T W)]] with W = L^-1 B: each pair needs only
// the 3x3 factor of its Schur complement, and the arithmetic is the 6-D factorisation's own, so it is as well
// conditioned when a mixture's covariance is small next to the unseen noise.
struct ActBlock {  // written whole by act_block
  double half_m2;       // |L^-1 (x - mean)|^2 / 2
  double inv_sqrt_det;  // 1 / sqrt(det A)
  Vec3 r;               // W^T z1: the shift of the odometry block's residual
  double R[6];          // W^T W, lower triangle (00, 10, 11, 20, 21, 22)
};

bool act_block(const Prepared& p, const Vec3& x, const Vec3& d1, const Mat3& V, const Mat3& B, ActBlock& out) {
  Mat3 c = p.cov, l;
  for (size_t i = 0; i < 3; ++i)
    for (size_t k = 0; k < 3; ++k) c[i * 3 + k] += d1[i] * d1[k] * V[i * 3 + k];
  if (!cholesky3(c, l)) return false;
  const Vec3 z = solve_lower3(l, {x[0] - p.mean[0], x[1] - p.mean[1], x[2] - p.mean[2]});
  Mat3 W;  // L^-1 B, column by column
  for (size_t col = 0; col < 3; ++col) {
    const Vec3 w = solve_lower3(l, {B[col], B[3 + col], B[6 + col]});
    for (size_t i = 0; i < 3; ++i) W[i * 3 + col] = w[i];
  }
  out.half_m2 = 0.5 * (z[0] * z[0] + z[1] * z[1] + z[2] * z[2]);
  out.inv_sqrt_det = 1.0 / (l[0] * l[4] * l[8]);
  for (size_t i = 0; i < 3; ++i) out.r[i] = W[i] * z[0] + W[3 + i] * z[1] + W[6 + i] * z[2];
  int k = 0;
  for (size_t i = 0; i < 3; ++i)
    for (size_t j = 0; j <= i; ++j) out.R[k++] = W[i] * W[j] + W[3 + i] * W[3 + j] + W[6 + i] * W[6 + j];
  return true;
}

// One pair's log N(v - r; 0, D - R) through the Schur complement's L D L^T factor (one square root per pair):
// the exponent in out, the determinant's factor 1 / sqrt(det) in inv_sqrt_det, so that the sum over pairs needs no
// log per pair. False when the Schur complement is not positive definite.
bool pair_log_lik(const ActBlock& a, const Mat3& D, const Vec3& vb, double& out, double& inv_sqrt_det) {
  const double s00 = D[0] - a.R[0], s10 = D[3] - a.R[1], s11 = D[4] - a.R[2], s20 = D[6] - a.R[3],
               s21 = D[7] - a.R[4], s22 = D[8] - a.R[5];
  const double d0 = s00;
  if (!(d0 > 0.0)) return false;
  const double l10 = s10 / d0, l20 = s20 / d0;
  const double d1 = s11 - l10 * s10;
  if (!(d1 > 0.0)) return false;
  const double l21 = (s21 - l20 * s10) / d1;
  const double d2 = s22 - l20 * s20 - l21 * l21 * d1;
  if (!(d2 > 0.0)) return false;
  const double e0 = vb[0] - a.r[0], e1 = vb[1] - a.r[1] - l10 * e0, e2 = vb[2] - a.r[2] - l20 * e0 - l21 * e1;
  out = -a.half_m2 - 0.5 * (e0 * e0 / d0 + e1 * e1 / d1 + e2 * e2 / d2);
  inv_sqrt_det = 1.0 / std::sqrt(d0 * d1 * d2);
  return true;
}

}  // namespace

// The pair (x, y) = (u0 + d1 eta', e0 - d2 eta') is Gaussian per pair of components: covariance
// [[Ca + D1 V D1, -D1 V D2], [-D2 V D1, Cb + D2 V D2]], factored blockwise (act_block).
JointLogLik unseen_noise_log_likelihood(const MixtureView& act, const MixtureView& odo, const Vec3& x, const Vec3& y,
                                        const Vec3& d1, const Vec3& d2, const Mat3& V) {
  Prepared pa[17], pb[17];
  const int na = prepare(act, pa), nb = prepare(odo, pb);
  JointLogLik r{-1e12, -1e12};
  if (na == 0 || nb == 0) return r;
  Mat3 B, D[17];
  Vec3 vb[17];
  for (size_t i = 0; i < 3; ++i)
    for (size_t k = 0; k < 3; ++k) B[i * 3 + k] = -d1[i] * d2[k] * V[i * 3 + k];
  for (int b = 0; b < nb; ++b) {
    for (size_t i = 0; i < 3; ++i) {
      vb[b][i] = y[i] - pb[b].mean[i];
      for (size_t k = 0; k < 3; ++k) D[b][i * 3 + k] = pb[b].cov[i * 3 + k] + d2[i] * d2[k] * V[i * 3 + k];
    }
  }
  // Weighted sums (log_sum_exp_weighted): no log per component or pair.
  double marg[17], marg_w[17], joint[17 * 17], joint_w[17 * 17];
  int nj = 0, nm = 0;
  for (int a = 0; a < na; ++a) {
    ActBlock blk;
    if (!act_block(pa[a], x, d1, V, B, blk)) continue;
    marg_w[nm] = pa[a].w * blk.inv_sqrt_det;
    marg[nm++] = -blk.half_m2;
    for (int b = 0; b < nb; ++b) {
      double l, f;
      if (!pair_log_lik(blk, D[b], vb[b], l, f)) continue;
      joint_w[nj] = pa[a].w * blk.inv_sqrt_det * pb[b].w * f;
      joint[nj++] = l;
    }
  }
  if (nj == 0 || nm == 0) return r;
  r.actuation = log_sum_exp_weighted(marg, marg_w, static_cast<size_t>(nm)) - 1.5 * kLog2Pi;
  r.total = log_sum_exp_weighted(joint, joint_w, static_cast<size_t>(nj)) - 3.0 * kLog2Pi;
  return r;
}

int conditional_odometry(const MixtureView& act, const MixtureView& odo, const Vec3& x, const Vec3& d1, const Vec3& d2,
                         const Mat3& V, ConditionalComponent* out, double& log_px) {
  Prepared pa[17], pb[17];
  const int na = prepare(act, pa), nb = prepare(odo, pb);
  double marg[17], log_wb[17];  // the odometry weights' logs, once, not per pair
  for (int b = 0; b < nb; ++b) log_wb[b] = std::log(pb[b].w);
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
    marg[a] = ok[a] ? std::log(pa[a].w) - 0.5 * ld - 1.5 * kLog2Pi - 0.5 * quad(mi[a], da[a]) : -1e300;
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
      c.log_w = marg[a] - log_px + log_wb[b];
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
