#include "calib/unseen_em.h"

#include <cmath>

#include "calib/newton.h"

namespace ans::calib {

using Mat6 = Eigen::Matrix<double, 6, 6>;
using Vec6 = Eigen::Matrix<double, 6, 1>;

namespace {

Eigen::Matrix3d to_eigen(const motion::Mat3& m) {
  Eigen::Matrix3d r;
  for (int i = 0; i < 9; ++i) r(i / 3, i % 3) = m[static_cast<size_t>(i)];
  return r;
}

void store(const Eigen::Matrix3d& m, motion::Mat3& out) {
  for (int i = 0; i < 9; ++i) out[static_cast<size_t>(i)] = 0.5 * (m(i / 3, i % 3) + m(i % 3, i / 3));
}

// Per component pair (a, b): the inverse of the 6-D covariance [[A_a + V, -V], [-V, B_b + V]] and the log of the
// pair's weight times its Gaussian normaliser. False when a pair's covariance is not positive definite.
bool pair_terms(const motion::Gmm3& actuation, const motion::Gmm3& odometry, const Eigen::Matrix3d& V,
                std::vector<Mat6>& cinv, std::vector<double>& lognorm) {
  const int Ka = static_cast<int>(actuation.components.size()), Kb = static_cast<int>(odometry.components.size());
  bool ok = true;
  for (int a = 0; a < Ka; ++a)
    for (int b = 0; b < Kb; ++b) {
      const int p = a * Kb + b;
      Mat6 C;
      C << to_eigen(actuation.components[a].cov) + V, -V, -V, to_eigen(odometry.components[b].cov) + V;
      Eigen::LLT<Mat6> llt(C);
      ok &= llt.info() == Eigen::Success;
      const Mat6 L = llt.matrixL();
      cinv[p] = llt.solve(Mat6::Identity());
      lognorm[p] = std::log(actuation.components[a].weight * odometry.components[b].weight) -
                   L.diagonal().array().log().sum() - 3.0 * std::log(2 * M_PI);
    }
  return ok;
}

}  // namespace

double unseen_em(const std::vector<motion::Vec3>& u, const std::vector<motion::Vec3>& e, motion::Gmm3& actuation,
                 motion::Gmm3& odometry, Eigen::Matrix3d& V, int iterations) {
  const size_t n = u.size();
  const int Ka = static_cast<int>(actuation.components.size()), Kb = static_cast<int>(odometry.components.size());
  Eigen::Vector3d mask;
  for (int c = 0; c < 3; ++c) mask[c] = V(c, c) > 0 ? 1.0 : 0.0;
  // Floors: a component may not shrink below 1e-6 of the data's variance per axis (quantised data would collapse).
  Eigen::Vector3d fu = Eigen::Vector3d::Zero(), fe = Eigen::Vector3d::Zero(), mu = fu, me = fe;
  for (size_t i = 0; i < n; ++i)
    for (int c = 0; c < 3; ++c) mu[c] += u[i][c] / n, me[c] += e[i][c] / n;
  for (size_t i = 0; i < n; ++i)
    for (int c = 0; c < 3; ++c) fu[c] += std::pow(u[i][c] - mu[c], 2) / n, fe[c] += std::pow(e[i][c] - me[c], 2) / n;
  fu *= 1e-6;
  fe *= 1e-6;
  const int P = Ka * Kb;
  std::vector<Mat6> cinv(P);
  std::vector<double> lognorm(P);
  std::vector<Eigen::Matrix<double, 3, 6>> gain(P);  // posterior mean of eta = gain * z
  std::vector<Eigen::Matrix3d> post(P);              // posterior covariance of eta
  std::vector<double> r(P);
  double prev = -1e300, ll = 0;
  for (int it = 0; it < iterations; ++it) {
    pair_terms(actuation, odometry, V, cinv, lognorm);
    for (int a = 0; a < Ka; ++a)
      for (int b = 0; b < Kb; ++b) {
        const int p = a * Kb + b;
        Eigen::Matrix<double, 3, 6> cov_eta_z;
        cov_eta_z << V, -V;
        gain[p] = cov_eta_z * cinv[p];
        post[p] = V - gain[p] * cov_eta_z.transpose();
      }
    // E-step statistics.
    std::vector<double> Na(Ka, 0), Nb(Kb, 0);
    std::vector<Eigen::Vector3d> Su(Ka, Eigen::Vector3d::Zero()), Se(Kb, Eigen::Vector3d::Zero());
    std::vector<Eigen::Matrix3d> Suu(Ka, Eigen::Matrix3d::Zero()), See(Kb, Eigen::Matrix3d::Zero());
    Eigen::Matrix3d Sv = Eigen::Matrix3d::Zero();
    ll = 0;
    for (size_t i = 0; i < n; ++i) {
      double mx = -1e300;
      std::vector<Vec6> z(P);
      for (int a = 0; a < Ka; ++a)
        for (int b = 0; b < Kb; ++b) {
          const int p = a * Kb + b;
          for (int c = 0; c < 3; ++c) {
            z[p][c] = u[i][c] - actuation.components[a].mean[c];
            z[p][3 + c] = e[i][c] - odometry.components[b].mean[c];
          }
          r[p] = lognorm[p] - 0.5 * z[p].dot(cinv[p] * z[p]);
          mx = std::max(mx, r[p]);
        }
      double s = 0;
      for (int p = 0; p < P; ++p) s += std::exp(r[p] - mx);
      ll += mx + std::log(s);
      for (int a = 0; a < Ka; ++a)
        for (int b = 0; b < Kb; ++b) {
          const int p = a * Kb + b;
          const double w = std::exp(r[p] - mx) / s;
          if (w < 1e-12) continue;
          const Eigen::Vector3d m = gain[p] * z[p];
          const Eigen::Vector3d uw(u[i][0] - m[0], u[i][1] - m[1], u[i][2] - m[2]);  // the seen part
          const Eigen::Vector3d ew(e[i][0] + m[0], e[i][1] + m[1], e[i][2] + m[2]);  // the encoder's own error
          Na[a] += w, Nb[b] += w;
          Su[a] += w * uw, Se[b] += w * ew;
          Suu[a] += w * (uw * uw.transpose() + post[p]);
          See[b] += w * (ew * ew.transpose() + post[p]);
          Sv += w * (m * m.transpose() + post[p]);
        }
    }
    // M-step.
    for (int a = 0; a < Ka; ++a) {
      if (Na[a] < 3) continue;
      auto& g = actuation.components[a];
      const Eigen::Vector3d m = Su[a] / Na[a];
      Eigen::Matrix3d c = Suu[a] / Na[a] - m * m.transpose();
      c.diagonal() += fu;
      g.weight = Na[a] / n;
      for (int k = 0; k < 3; ++k) g.mean[k] = m[k];
      store(c, g.cov);
    }
    for (int b = 0; b < Kb; ++b) {
      if (Nb[b] < 3) continue;
      auto& g = odometry.components[b];
      const Eigen::Vector3d m = Se[b] / Nb[b];
      Eigen::Matrix3d c = See[b] / Nb[b] - m * m.transpose();
      c.diagonal() += fe;
      g.weight = Nb[b] / n;
      for (int k = 0; k < 3; ++k) g.mean[k] = m[k];
      store(c, g.cov);
    }
    V = mask.asDiagonal() * (Sv / static_cast<double>(n)) * mask.asDiagonal();
    V = 0.5 * (V + V.transpose());
    actuation.finalize("refit base actuation");
    odometry.finalize("refit base odometry");
    if (it > 20 && std::abs(ll - prev) < 1e-11 * std::abs(ll)) break;
    prev = ll;
  }
  return ll;
}

}  // namespace ans::calib

namespace ans::calib {

namespace {

// L = diag(exp(d)) T with T unit lower triangular: p = (d_0..d_{m-1}, T's strictly lower entries).
Eigen::MatrixXd cholesky_from(const double* p, int m) {
  Eigen::MatrixXd L = Eigen::MatrixXd::Identity(m, m);
  int k = m;
  for (int i = 0; i < m; ++i)
    for (int j = 0; j < i; ++j) L(i, j) = p[k++];
  for (int i = 0; i < m; ++i) L.row(i) *= std::exp(p[i]);
  return L;
}

void params_from(const Eigen::MatrixXd& C, std::vector<double>& out) {
  const int m = static_cast<int>(C.rows());
  const Eigen::MatrixXd L = Eigen::LLT<Eigen::MatrixXd>(C).matrixL();
  for (int i = 0; i < m; ++i) out.push_back(std::log(L(i, i)));
  for (int i = 0; i < m; ++i)
    for (int j = 0; j < i; ++j) out.push_back(L(i, j) / L(i, i));
}

}  // namespace

double unseen_ml_gaussian(const std::vector<motion::Vec3>& u, const std::vector<motion::Vec3>& e,
                          motion::Gaussian3& actuation, motion::Gaussian3& odometry, Eigen::Matrix3d& V) {
  const double n = static_cast<double>(u.size());
  Vec6 mean = Vec6::Zero();
  for (size_t i = 0; i < u.size(); ++i)
    for (int c = 0; c < 3; ++c) mean[c] += u[i][c] / n, mean[3 + c] += e[i][c] / n;
  Mat6 S = Mat6::Zero();
  for (size_t i = 0; i < u.size(); ++i) {
    Vec6 z;
    for (int c = 0; c < 3; ++c) z[c] = u[i][c] - mean[c], z[3 + c] = e[i][c] - mean[3 + c];
    S += z * z.transpose() / n;
  }
  std::vector<int> active;
  for (int c = 0; c < 3; ++c)
    if (V(c, c) > 0) active.push_back(c);
  const int m = static_cast<int>(active.size());
  Eigen::MatrixXd Va(m, m);
  for (int i = 0; i < m; ++i)
    for (int j = 0; j < m; ++j) Va(i, j) = V(active[i], active[j]);
  std::vector<double> x0;
  params_from(to_eigen(actuation.cov), x0);
  params_from(to_eigen(odometry.cov), x0);
  if (m > 0) params_from(Va + 1e-12 * Eigen::MatrixXd::Identity(m, m) * Va.diagonal().maxCoeff(), x0);
  // Floors (1e-6 of each side's variance per axis): the odometry's own error may be a quantisation step, and the
  // maximum of the likelihood then sits where its covariance is singular.
  Eigen::Vector3d floor_a, floor_b;
  for (int c = 0; c < 3; ++c) floor_a[c] = 1e-6 * S(c, c), floor_b[c] = 1e-6 * S(3 + c, 3 + c);
  const auto unpack = [&](const std::vector<double>& p, Eigen::Matrix3d& Ca, Eigen::Matrix3d& Cb, Eigen::Matrix3d& Vv) {
    const Eigen::MatrixXd La = cholesky_from(p.data(), 3), Lb = cholesky_from(p.data() + 6, 3);
    Ca = La * La.transpose();
    Cb = Lb * Lb.transpose();
    Ca.diagonal() += floor_a;
    Cb.diagonal() += floor_b;
    Vv.setZero();
    if (m > 0) {
      const Eigen::MatrixXd Lv = cholesky_from(p.data() + 12, m);
      const Eigen::MatrixXd W = Lv * Lv.transpose();
      for (int i = 0; i < m; ++i)
        for (int j = 0; j < m; ++j) Vv(active[i], active[j]) = W(i, j);
    }
  };
  // The Gaussian log-likelihood given the sample covariance: -n/2 (log det C + tr(C^-1 S)) + const.
  const auto f = [&](const std::vector<double>& p) {
    Eigen::Matrix3d Ca, Cb, Vv;
    unpack(p, Ca, Cb, Vv);
    Mat6 C;
    C << Ca + Vv, -Vv, -Vv, Cb + Vv;
    Eigen::LLT<Mat6> llt(C);
    if (llt.info() != Eigen::Success) return -1e300;
    const Mat6 L = llt.matrixL();
    return -0.5 * n * (2.0 * L.diagonal().array().log().sum() + llt.solve(S).trace());
  };
  const NewtonResult r = newton_maximize(f, x0, std::vector<double>(x0.size(), 0.01),
                                         std::vector<double>(x0.size(), -1e300), 200);
  Eigen::Matrix3d Ca, Cb;
  unpack(r.x, Ca, Cb, V);
  for (int c = 0; c < 3; ++c) actuation.mean[c] = mean[c], odometry.mean[c] = mean[3 + c];
  store(Ca, actuation.cov);
  store(Cb, odometry.cov);
  actuation.finalize("refit base actuation");
  odometry.finalize("refit base odometry");
  return r.f - 3.0 * n * std::log(2 * M_PI);
}

double unseen_log_likelihood(const std::vector<motion::Vec3>& u, const std::vector<motion::Vec3>& e,
                             const motion::Gmm3& actuation, const motion::Gmm3& odometry, const Eigen::Matrix3d& V) {
  const int Ka = static_cast<int>(actuation.components.size()), Kb = static_cast<int>(odometry.components.size());
  const int P = Ka * Kb;
  std::vector<Mat6> cinv(P);
  std::vector<double> lognorm(P), r(P);
  if (!pair_terms(actuation, odometry, V, cinv, lognorm)) return -1e300;
  double ll = 0;
  for (size_t i = 0; i < u.size(); ++i) {
    double mx = -1e300;
    for (int a = 0; a < Ka; ++a)
      for (int b = 0; b < Kb; ++b) {
        const int p = a * Kb + b;
        Vec6 z;
        for (int c = 0; c < 3; ++c)
          z[c] = u[i][c] - actuation.components[a].mean[c], z[3 + c] = e[i][c] - odometry.components[b].mean[c];
        r[p] = lognorm[p] - 0.5 * z.dot(cinv[p] * z);
        mx = std::max(mx, r[p]);
      }
    double s = 0;
    for (int p = 0; p < P; ++p) s += std::exp(r[p] - mx);
    ll += mx + std::log(s);
  }
  return ll;
}

double unseen_polish_scales(const std::vector<motion::Vec3>& u, const std::vector<motion::Vec3>& e,
                            motion::Gmm3& actuation, motion::Gmm3& odometry, Eigen::Matrix3d& V) {
  const motion::Gmm3 a0 = actuation, o0 = odometry;
  const Eigen::Matrix3d V0 = V;
  const auto scaled = [](const motion::Mat3& c, const double* t) {
    motion::Mat3 out;
    for (int i = 0; i < 9; ++i) out[static_cast<size_t>(i)] = c[static_cast<size_t>(i)] * std::exp(t[i / 3] + t[i % 3]);
    return out;
  };
  // Parameters: per-axis log standard-deviation scales of the actuation components, the odometry components, V.
  const auto apply = [&](const std::vector<double>& t, motion::Gmm3& ga, motion::Gmm3& go, Eigen::Matrix3d& Vt) {
    ga = a0;
    go = o0;
    for (auto& c : ga.components) c.cov = scaled(c.cov, t.data());
    for (auto& c : go.components) c.cov = scaled(c.cov, t.data() + 3);
    const Eigen::Vector3d d(std::exp(t[6]), std::exp(t[7]), std::exp(t[8]));
    Vt = d.asDiagonal() * V0 * d.asDiagonal();
  };
  const auto f = [&](const std::vector<double>& t) {
    motion::Gmm3 ga, go;
    Eigen::Matrix3d Vt;
    apply(t, ga, go, Vt);
    return unseen_log_likelihood(u, e, ga, go, Vt);
  };
  const std::vector<double> t0(9, 0.0);
  const NewtonResult r = newton_maximize(f, t0, std::vector<double>(9, 0.01), std::vector<double>(9, -20.0), 30);
  if (!(r.f > f(t0))) return f(t0);
  apply(r.x, actuation, odometry, V);
  actuation.finalize("refit base actuation");
  odometry.finalize("refit base odometry");
  return r.f;
}

}  // namespace ans::calib
