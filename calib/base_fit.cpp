#include "calib/base_fit.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Dense>

#include "calib/unseen_em.h"
#include "common/error.h"
#include "common/rng.h"

namespace ans::calib {

using motion::Gaussian3;
using motion::Gmm3;
using motion::Mat3;
using motion::Vec3;

void BaseFitOptions::validate() const {
  require(max_components >= 1 && max_components <= 8, "refit base: max components must be in [1, 8]");
  require(folds >= 2 && folds <= 20, "refit base: folds must be in [2, 20]");
  require(min_steps_per_component >= 10, "refit base: min steps per component must be >= 10");
}

namespace {

Mat3 covariance_of(const std::vector<Vec3>& p, const std::vector<double>& w, const Vec3& mean, double sw) {
  Mat3 c{};
  for (size_t i = 0; i < p.size(); ++i)
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) c[a * 3 + b] += w[i] * (p[i][a] - mean[a]) * (p[i][b] - mean[b]);
  for (double& v : c) v /= sw;
  return c;
}

// Keeps a component from collapsing onto quantised values: a floor of 1e-4 of the data's variance per axis.
void regularise(Mat3& c, const Vec3& data_var) {
  for (int a = 0; a < 3; ++a) c[a * 4] += std::max(1e-4 * data_var[a], 1e-14);
}

}  // namespace

Gmm3 fit_gmm(const std::vector<Vec3>& points, int components, uint64_t seed) {
  const size_t n = points.size();
  require(n >= 10, "refit base: fewer than 10 steps for a mixture");
  const int K = std::max(1, std::min<int>(components, static_cast<int>(n / 10)));
  std::vector<double> ones(n, 1.0);
  Vec3 mean{};
  for (const auto& p : points)
    for (int a = 0; a < 3; ++a) mean[a] += p[a] / static_cast<double>(n);
  const Mat3 all = covariance_of(points, ones, mean, static_cast<double>(n));
  const Vec3 var{all[0], all[4], all[8]};
  Gmm3 g;
  // k-means++ style seeds (distance scaled per axis), then EM.
  Rng rng = make_rng(seed, 77);
  std::vector<Vec3> centres{points[std::uniform_int_distribution<size_t>(0, n - 1)(rng)]};
  std::vector<double> d2(n);
  while (static_cast<int>(centres.size()) < K) {
    double total = 0;
    for (size_t i = 0; i < n; ++i) {
      double best = 1e300;
      for (const auto& c : centres) {
        double s = 0;
        for (int a = 0; a < 3; ++a) s += (points[i][a] - c[a]) * (points[i][a] - c[a]) / std::max(var[a], 1e-30);
        best = std::min(best, s);
      }
      d2[i] = best;
      total += best;
    }
    double r = std::uniform_real_distribution<double>(0, total)(rng);
    size_t pick = 0;
    for (; pick + 1 < n && r > d2[pick]; ++pick) r -= d2[pick];
    centres.push_back(points[pick]);
  }
  for (int k = 0; k < K; ++k) {
    Gaussian3 c;
    c.weight = 1.0 / K;
    c.mean = centres[static_cast<size_t>(k)];
    c.cov = all;
    for (double& v : c.cov) v /= K * K;  // narrower than the data so the seeds separate
    regularise(c.cov, var);
    c.finalize("refit base component");
    g.components.push_back(c);
  }
  std::vector<std::vector<double>> resp(static_cast<size_t>(K), std::vector<double>(n));
  double prev = -1e300;
  for (int it = 0; it < 200 && K > 1; ++it) {
    double ll = 0;
    std::vector<double> lp(static_cast<size_t>(K));
    for (size_t i = 0; i < n; ++i) {
      for (int k = 0; k < K; ++k) lp[k] = std::log(g.components[k].weight) + g.components[k].log_pdf(points[i], 1.0);
      const double t = motion::log_sum_exp(lp.data(), lp.size());
      ll += t;
      for (int k = 0; k < K; ++k) resp[k][i] = std::exp(lp[k] - t);
    }
    for (int k = 0; k < K; ++k) {
      double sw = 0;
      Vec3 m{};
      for (size_t i = 0; i < n; ++i) {
        sw += resp[k][i];
        for (int a = 0; a < 3; ++a) m[a] += resp[k][i] * points[i][a];
      }
      if (sw < 3.0) continue;  // a starved component keeps its last parameters
      for (double& v : m) v /= sw;
      Gaussian3& c = g.components[k];
      c.weight = sw / static_cast<double>(n);
      c.mean = m;
      c.cov = covariance_of(points, resp[k], m, sw);
      regularise(c.cov, var);
      c.finalize("refit base component");
    }
    if (ll - prev < 1e-7 * std::abs(ll)) break;
    prev = ll;
  }
  if (K == 1) {
    g.components[0].mean = mean;
    g.components[0].cov = all;
    regularise(g.components[0].cov, var);
  }
  g.finalize("refit base mixture");
  return g;
}

BaseFitReport refit_base(const motion::MotionModel& model, const StepSet& data, const BaseFitOptions& opt) {
  opt.validate();
  BaseFitReport r;
  r.model = model;
  const motion::BoundModel b = model.bind(data.log->schema);
  for (int a = 0; a < motion::kNumMoveActions; ++a) {
    const auto act = static_cast<motion::Action>(a);
    std::vector<Vec3> u, e;
    std::vector<int> episode;
    for (size_t i = 0; i < data.size(); ++i) {
      if (data.steps[i].action != act) continue;
      const auto nm = b.nominal(data.contexts[i], data.steps[i].u, data.steps[i].o);
      u.push_back(nm.actuation);
      e.push_back(nm.odometry);
      episode.push_back(data.steps[i].episode);
    }
    const std::string name(motion::action_name(act));
    require(u.size() >= 20, "refit base: " + name + " has " + std::to_string(u.size()) + " steps; at least 20 are needed");
    // Motion the encoders do not see (ground scatter) moves the actuation and the odometry error by the same amount
    // with opposite signs: minus their cross-covariance is its covariance V. The mixtures are fitted to the raw
    // increments and V is taken out of every component, so the pair keeps its correlation and its marginals.
    Eigen::Matrix3d V = Eigen::Matrix3d::Zero();
    if (opt.unseen_noise) {
      const double n = static_cast<double>(u.size());
      Eigen::Vector3d mu = Eigen::Vector3d::Zero(), me = Eigen::Vector3d::Zero();
      for (size_t i = 0; i < u.size(); ++i)
        for (int c = 0; c < 3; ++c) mu[c] += u[i][c] / n, me[c] += e[i][c] / n;
      Eigen::Matrix3d cue = Eigen::Matrix3d::Zero(), cu = Eigen::Matrix3d::Zero(), ce = Eigen::Matrix3d::Zero();
      for (size_t i = 0; i < u.size(); ++i) {
        Eigen::Vector3d du, de;
        for (int c = 0; c < 3; ++c) du[c] = u[i][c] - mu[c], de[c] = e[i][c] - me[c];
        cue += du * de.transpose() / n;
        cu += du * du.transpose() / n;
        ce += de * de.transpose() / n;
      }
      const Eigen::Matrix3d m = -0.5 * (cue + cue.transpose());
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(m);
      V = es.eigenvectors() * es.eigenvalues().cwiseMax(0.0).asDiagonal() * es.eigenvectors().transpose();
      // Only components whose covariance is clearly negative (4 standard errors under independence) take part.
      for (int c = 0; c < 3; ++c)
        if (!(-cue(c, c) > 4.0 * std::sqrt(cu(c, c) * ce(c, c) / n))) V.row(c).setZero(), V.col(c).setZero();
      // V cannot exceed either side's own spread.
      for (int c = 0; c < 3; ++c) {
        const double cap = 0.999 * std::min(cu(c, c), ce(c, c));
        if (V(c, c) > cap) {
          const double f = std::sqrt(cap / V(c, c));
          V.row(c) *= f;
          V.col(c) *= f;
        }
      }
    }
    // Every component of both mixtures must keep a positive definite remainder after V is taken out: V is shrunk
    // until it fits the narrowest (a mixture of narrow modes leaves less room than the overall spread).
    const auto fits = [&](const Gmm3& g, double t) {
      for (const auto& comp : g.components) {
        Eigen::Matrix3d S;
        for (int i = 0; i < 9; ++i) S(i / 3, i % 3) = comp.cov[static_cast<size_t>(i)];
        const Eigen::Vector3d sd = S.diagonal().cwiseSqrt();
        const Eigen::Matrix3d R = sd.asDiagonal().inverse() * (S - t * V) * sd.asDiagonal().inverse();
        if (Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(R).eigenvalues().minCoeff() < 1e-4) return false;
      }
      return true;
    };
    const auto take_out = [&](Gmm3& g) {
      for (auto& comp : g.components)
        for (int i = 0; i < 9; ++i) comp.cov[static_cast<size_t>(i)] -= V(i / 3, i % 3);
      g.finalize("refit base mixture");
    };
    for (int part = 0; part < 2; ++part) {
      const auto& pts = part == 0 ? u : e;
      BaseFitReport::Choice ch;
      ch.what = name + (part == 0 ? " actuation" : " odometry error");
      ch.steps = pts.size();
      const int kmax = std::max(1, std::min<int>(opt.max_components, static_cast<int>(pts.size()) / opt.min_steps_per_component));
      int best = 1;
      double best_ll = -1e300;
      for (int k = 1; k <= kmax; ++k) {
        double held = 0;
        size_t count = 0;
        for (int f = 0; f < opt.folds; ++f) {
          std::vector<Vec3> tr, te;
          for (size_t i = 0; i < pts.size(); ++i) (episode[i] % opt.folds == f ? te : tr).push_back(pts[i]);
          if (tr.size() < 10 || te.empty()) continue;
          const Gmm3 g = fit_gmm(tr, k, opt.seed + static_cast<uint64_t>(f));
          for (const auto& p : te) held += g.log_pdf(p, 1.0);
          count += te.size();
        }
        const double per = count ? held / static_cast<double>(count) : -1e300;
        ch.heldout_ll_per_step.push_back(per);
        if (per > best_ll + 1e-9) {
          best_ll = per;
          best = k;
        }
      }
      ch.chosen = best;
      (part == 0 ? r.model.actions[static_cast<size_t>(a)].actuation : r.model.actions[static_cast<size_t>(a)].odometry) =
          fit_gmm(pts, best, opt.seed);
      r.choices.push_back(ch);
    }
    auto& am = r.model.actions[static_cast<size_t>(a)];
    am.fitted_on_steps = static_cast<int>(u.size());
    if (opt.unseen_noise && V.norm() > 0) {
      double lo = 0.0, hi = 1.0;
      if (!(fits(am.actuation, 1.0) && fits(am.odometry, 1.0))) {
        for (int it = 0; it < 30; ++it) {
          const double mid = 0.5 * (lo + hi);
          (fits(am.actuation, mid) && fits(am.odometry, mid) ? lo : hi) = mid;
        }
        V *= lo;
      }
      take_out(am.actuation);
      take_out(am.odometry);
      // EM first (robust), then Newton where it crawls: on everything for one Gaussian each, on the spreads for
      // mixtures.
      unseen_em(u, e, am.actuation, am.odometry, V, 500);
      if (am.actuation.components.size() == 1 && am.odometry.components.size() == 1)
        unseen_ml_gaussian(u, e, am.actuation.components[0], am.odometry.components[0], V);
      else
        unseen_polish_scales(u, e, am.actuation, am.odometry, V);
    }
    if (opt.unseen_noise)
      for (int i = 0; i < 9; ++i) am.unseen_cov[static_cast<size_t>(i)] = V(i / 3, i % 3);
  }
  r.model.validate();
  return r;
}

}  // namespace ans::calib
