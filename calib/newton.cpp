#include "calib/newton.h"

#include <algorithm>
#include <cmath>

namespace ans::calib {

// Maximises a smooth function of a few parameters: Newton steps with central-difference derivatives, a
// backtracking line search and step sizes adapted to the curvature. lo bounds each parameter from below.
NewtonResult newton_maximize(const std::function<double(const std::vector<double>&)>& f, std::vector<double> x,
                             std::vector<double> h, const std::vector<double>& lo, int max_iter) {
  const int P = static_cast<int>(x.size());
  NewtonResult r;
  double fx = f(x);
  Eigen::VectorXd g(P);
  Eigen::MatrixXd H(P, P);
  for (int it = 0; it < max_iter; ++it) {
    for (int i = 0; i < P; ++i) {
      auto xp = x, xm = x;
      xp[i] += h[i];
      xm[i] -= h[i];
      const double fp = f(xp), fm = f(xm);
      g[i] = (fp - fm) / (2 * h[i]);
      H(i, i) = (fp - 2 * fx + fm) / (h[i] * h[i]);
    }
    for (int i = 0; i < P; ++i)
      for (int j = i + 1; j < P; ++j) {
        auto a = x, b = x, c = x, d = x;
        a[i] += h[i], a[j] += h[j];
        b[i] += h[i], b[j] -= h[j];
        c[i] -= h[i], c[j] += h[j];
        d[i] -= h[i], d[j] -= h[j];
        H(i, j) = H(j, i) = (f(a) - f(b) - f(c) + f(d)) / (4 * h[i] * h[j]);
      }
    // Step sizes follow the curvature: about half a standard error.
    bool resized = false;
    for (int i = 0; i < P; ++i)
      if (H(i, i) < 0) {
        const double hn = 0.5 / std::sqrt(-H(i, i));
        if (hn < 0.2 * h[i] || hn > 5 * h[i]) resized = true;
        h[i] = std::clamp(hn, 0.2 * h[i], 5 * h[i]);
      }
    Eigen::MatrixXd N = -H;
    Eigen::LLT<Eigen::MatrixXd> llt(N);
    Eigen::VectorXd step;
    if (llt.info() == Eigen::Success) {
      step = llt.solve(g);
    } else {
      // Not concave here (far from the optimum): scan each parameter over doubling steps uphill.
      step = Eigen::VectorXd::Zero(P);
      for (int i = 0; i < P; ++i) {
        const double dir = g[i] > 0 ? 1.0 : -1.0;
        double best = fx;
        for (double k = 1; k <= 1024; k *= 2) {
          auto xn = x;
          xn[i] = std::max(lo[i], x[i] + dir * k * h[i]);
          const double fn = f(xn);
          if (fn <= best) break;
          best = fn;
          step[i] = xn[i] - x[i];
        }
      }
    }
    const double predicted = 0.5 * g.dot(step);
    double t = 1.0;
    bool moved = false;
    for (int ls = 0; ls < 10; ++ls, t *= 0.5) {
      auto xn = x;
      for (int i = 0; i < P; ++i) xn[i] = std::max(lo[i], x[i] + t * step[i]);
      const double fn = f(xn);
      if (fn > fx) {
        x = xn;
        fx = fn;
        moved = true;
        break;
      }
    }
    if (!moved || (std::abs(predicted) < 1e-4 && !resized)) break;
  }
  r.x = x;
  r.f = fx;
  r.hessian = H;
  return r;
}

std::vector<double> standard_errors(const Eigen::MatrixXd& H) {
  const int P = static_cast<int>(H.rows());
  std::vector<double> se(P, 0.0);
  Eigen::MatrixXd N = -H;
  Eigen::LLT<Eigen::MatrixXd> llt(N);
  if (llt.info() != Eigen::Success) return se;
  const Eigen::MatrixXd cov = llt.solve(Eigen::MatrixXd::Identity(P, P));
  for (int i = 0; i < P; ++i) se[i] = std::sqrt(std::max(0.0, cov(i, i)));
  return se;
}

}  // namespace ans::calib
