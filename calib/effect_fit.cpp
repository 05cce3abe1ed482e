#include "calib/effect_fit.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <numeric>

#include <Eigen/Dense>

#include "calib/newton.h"
#include "common/error.h"

namespace ans::calib {

using motion::EffectKind;

namespace {

constexpr int kMinBlockSteps = 8;

// Typical parameter scales for the first finite-difference steps (adapted afterwards).
double initial_step(const motion::Effect& e, int param, double covariate_sd) {
  const EffectKind k = e.kind;
  if (k == EffectKind::Term) {
    using motion::Form;
    double base = e.form == Form::Offset ? (e.component == 2 ? 5e-4 : 2e-4)
                  : e.form == Form::Scale ? 1e-3
                  : e.channel == motion::Channel::Unseen ? (e.component == 2 ? 1e-3 : 3e-4)
                                                          : 0.02;
    const bool per_unit = (e.dependency == motion::DependencyType::Numeric || e.dependency == motion::DependencyType::Time) &&
                          ((e.shape == motion::Shape::Linear && param == 1) || (e.shape == motion::Shape::Hinge && param >= 1));
    return per_unit ? base / covariate_sd : base;
  }
  switch (k) {
    case EffectKind::Slip:
    case EffectKind::Gain:
    case EffectKind::Backlash:
    case EffectKind::Scale: return 1e-3 / covariate_sd;
    case EffectKind::NoiseScale: return 0.02 / covariate_sd;
    case EffectKind::Slope: return 2e-4;
    case EffectKind::CollisionSlide: return param == 0 ? 0.01 : 0.05;
    default: return 2e-4;  // bias: metres and radians
  }
}

}  // namespace

StepSet make_step_set(const MeasurementLog& log, const std::vector<bool>& use_episode) {
  StepSet d;
  d.log = &log;
  for (const Step& s : make_steps(log))
    if (use_episode[static_cast<size_t>(s.episode)]) d.steps.push_back(s);
  d.contexts.reserve(d.steps.size());
  for (const Step& s : d.steps) d.contexts.push_back(context(log, s));
  return d;
}

std::vector<double> step_log_likelihoods(const motion::BoundModel& b, const StepSet& d) {
  std::vector<double> ll(d.size());
  motion::EpisodeState st;
  int ep = -1;
  for (size_t i = 0; i < d.size(); ++i) {
    if (d.steps[i].episode != ep) {
      st = motion::EpisodeState{};
      ep = d.steps[i].episode;
    }
    ll[i] = b.log_likelihood(d.contexts[i], d.steps[i].u, d.steps[i].o, st).total();
  }
  return ll;
}

double sum_log_likelihood(const motion::BoundModel& b, const StepSet& d, const std::vector<int>& subset) {
  if (b.has_drift()) {
    const auto ll = step_log_likelihoods(b, d);
    return std::accumulate(ll.begin(), ll.end(), 0.0);
  }
  double s = 0.0;
  motion::EpisodeState st;
  for (int i : subset) s += b.log_likelihood(d.contexts[static_cast<size_t>(i)], d.steps[static_cast<size_t>(i)].u,
                                             d.steps[static_cast<size_t>(i)].o, st).total();
  return s;
}

FittedEffect fit_effect(const motion::MotionModel& base, motion::Effect effect, const StepSet& train,
                        const std::vector<double>& base_ll, bool warm_start) {
  using motion::DependencyType;
  FittedEffect out;
  const int P = effect.params_per_block();
  const int B = effect.blocks();
  // A user's expression starts from the values it was given (its parameters have no natural zero scale).
  const bool expression = effect.dependency == DependencyType::Expression;
  if (!warm_start && !(expression && effect.values.size() == static_cast<size_t>(P * B)))
    effect.values.assign(static_cast<size_t>(P * B), 0.0);
  effect.intervals.clear();
  // Numeric covariates are centred on their train mean, so the base model stays the reference point.
  double cov_sd = 1.0;
  if (effect.dependency == DependencyType::Numeric || effect.dependency == DependencyType::Time) {
    const int ni = train.log->schema.numeric_index(effect.depends_on);
    double s = 0, s2 = 0;
    int n = 0;
    for (size_t i = 0; i < train.size(); ++i) {
      if (!effect.applies_to(train.steps[i].action)) continue;
      const double c = effect.dependency == DependencyType::Time ? train.contexts[i].time_s
                       : ni >= 0 ? train.contexts[i].numeric[static_cast<size_t>(ni)] : std::nan("");
      if (!std::isfinite(c)) continue;
      s += c, s2 += c * c, ++n;
    }
    if (n > 1) {
      if (!warm_start) effect.center = s / n;
      cov_sd = std::sqrt(std::max(1e-24, s2 / n - (s / n) * (s / n)));
    }
  }
  motion::MotionModel m = base;
  m.effects.push_back(effect);
  motion::BoundModel b = m.bind(train.log->schema);
  const size_t idx = m.effects.size() - 1;
  std::vector<std::vector<int>> buckets(static_cast<size_t>(B));
  for (size_t i = 0; i < train.size(); ++i) {
    const int blk = b.effect_block(idx, train.contexts[i]);
    if (blk >= 0) {
      buckets[static_cast<size_t>(blk)].push_back(static_cast<int>(i));
      out.affected.push_back(static_cast<int>(i));
    }
  }
  std::vector<double> values = effect.values;
  std::vector<double> intervals(values.size() * 2, 0.0);
  const bool sequential = b.has_drift() || effect.kind == EffectKind::OdometryDrift;
  const auto base_sum = [&](const std::vector<int>& subset) {
    if (sequential) return std::accumulate(base_ll.begin(), base_ll.end(), 0.0);
    double s = 0;
    for (int i : subset) s += base_ll[static_cast<size_t>(i)];
    return s;
  };

  if (effect.kind == EffectKind::OdometryDrift) {
    // Random-walk and white-noise stds on a log scale, bounded away from zero; starting at a tenth of the
    // odometry noise.
    std::vector<double> z(6), lo(6), h(6, 0.15);
    for (int k = 0; k < 6; ++k) {
      double var = 0;
      for (const auto& am : base.actions) var += am.odometry.covariance()[(k % 3) * 4] / motion::kNumMoveActions;
      const double sd = std::sqrt(var);
      z[k] = warm_start && values[k] > 0 ? std::log(values[k]) : std::log(0.1 * sd);
      lo[k] = std::log(1e-4 * sd);
    }
    const auto f = [&](const std::vector<double>& zz) {
      for (int k = 0; k < 6; ++k) values[k] = std::exp(zz[k]);
      b.set_values(idx, values);
      return sum_log_likelihood(b, train, out.affected);
    };
    // The walk must earn its place beyond white noise alone (which any odometry noise term also gives): fitted
    // without it first, the drift counts only if adding the walk is significant by BIC.
    std::vector<double> zw(z.begin() + 3, z.end()), low(lo.begin() + 3, lo.end()), hw(3, 0.15);
    const auto fw = [&](const std::vector<double>& w) {
      std::vector<double> zz = {lo[0], lo[1], lo[2], w[0], w[1], w[2]};
      return f(zz);
    };
    const NewtonResult white = newton_maximize(fw, zw, hw, low, 8);
    const NewtonResult r = newton_maximize(f, z, h, lo, 8);
    const auto se = standard_errors(r.hessian);
    for (int k = 0; k < 6; ++k) {
      values[k] = std::exp(r.x[k]);
      const bool at_bound = r.x[k] <= lo[k] + 1e-9;
      intervals[2 * k] = at_bound ? 0.0 : std::exp(r.x[k] - 1.96 * se[k]);
      intervals[2 * k + 1] = std::exp(r.x[k] + 1.96 * (se[k] > 0 ? se[k] : 1.0));
    }
    const double n = static_cast<double>(std::max<size_t>(train.size(), 2));
    out.num_params = 2.0 * (r.f - white.f) > 3.0 * std::log(n) + 10.0 ? 6 : 0;
  } else if (effect.kind == EffectKind::Mixture) {
    const auto& subset = buckets[0];
    if (static_cast<int>(subset.size()) >= 5 * kMinBlockSteps) {
      const bool act = effect.target == motion::Target::Actuation;
      const motion::Action a = train.steps[static_cast<size_t>(subset[0])].action;
      const motion::Gmm3& gmm = act ? base.action(a).actuation : base.action(a).odometry;
      motion::MotionModel m0 = base;
      const motion::BoundModel b0 = m0.bind(train.log->schema);
      const size_t n = subset.size();
      std::vector<motion::Vec3> y(n);
      std::vector<double> lb(n);
      for (size_t i = 0; i < n; ++i) {
        const size_t s = static_cast<size_t>(subset[i]);
        const auto nm = b0.nominal(train.contexts[s], train.steps[s].u, train.steps[s].o);
        y[i] = act ? nm.actuation : nm.odometry;
        lb[i] = gmm.log_pdf(y[i], act ? nm.actuation_scale : nm.odometry_scale);
      }
      // Start the new component on the worst-explained tenth of the steps.
      std::vector<size_t> order(n);
      std::iota(order.begin(), order.end(), 0);
      std::sort(order.begin(), order.end(), [&](size_t p, size_t q) { return lb[p] < lb[q]; });
      std::vector<double> resp(n, 0.0);
      for (size_t k = 0; k < std::max<size_t>(n / 10, 5); ++k) resp[order[k]] = 1.0;
      const motion::Mat3 base_cov = gmm.covariance();
      double w = 0.1;
      motion::Gaussian3 comp;
      bool ok = false;
      for (int it = 0; it < 40; ++it) {
        double sr = 0;
        motion::Vec3 mu{};
        for (size_t i = 0; i < n; ++i) {
          sr += resp[i];
          for (int d = 0; d < 3; ++d) mu[d] += resp[i] * y[i][d];
        }
        if (sr < 3.0) { ok = false; break; }
        for (double& v : mu) v /= sr;
        motion::Mat3 c{};
        for (size_t i = 0; i < n; ++i)
          for (int p = 0; p < 3; ++p)
            for (int q = 0; q < 3; ++q) c[p * 3 + q] += resp[i] * (y[i][p] - mu[p]) * (y[i][q] - mu[q]) / sr;
        for (int d = 0; d < 3; ++d) c[d * 4] += 1e-3 * base_cov[d * 4];  // keeps the component from collapsing
        if (it > 0) w = std::clamp(sr / static_cast<double>(n), 1e-4, 0.5);  // an extra mode is the minority
        comp.mean = mu;
        comp.cov = c;
        if (!motion::cholesky3(c, comp.chol)) { ok = false; break; }
        comp.log_norm = -0.5 * motion::log_det_from_chol3(comp.chol) - 1.5 * 1.8378770664093453;
        ok = true;
        for (size_t i = 0; i < n; ++i) {
          const double le = std::log(w) + comp.log_pdf(y[i], 1.0);
          const double lbase = std::log(1 - w) + lb[i];
          resp[i] = 1.0 / (1.0 + std::exp(lbase - le));
        }
      }
      if (ok) {
        const double p[10] = {w, comp.mean[0], comp.mean[1], comp.mean[2], comp.cov[0], comp.cov[1], comp.cov[2],
                              comp.cov[4], comp.cov[5], comp.cov[8]};
        values.assign(p, p + 10);
        const double ne = std::max(1.0, w * static_cast<double>(n));
        const double se[10] = {std::sqrt(w * (1 - w) / static_cast<double>(n)),
                               std::sqrt(comp.cov[0] / ne), std::sqrt(comp.cov[4] / ne), std::sqrt(comp.cov[8] / ne),
                               std::sqrt(2 * comp.cov[0] * comp.cov[0] / ne),
                               std::sqrt((comp.cov[0] * comp.cov[4] + comp.cov[1] * comp.cov[1]) / ne),
                               std::sqrt((comp.cov[0] * comp.cov[8] + comp.cov[2] * comp.cov[2]) / ne),
                               std::sqrt(2 * comp.cov[4] * comp.cov[4] / ne),
                               std::sqrt((comp.cov[4] * comp.cov[8] + comp.cov[5] * comp.cov[5]) / ne),
                               std::sqrt(2 * comp.cov[8] * comp.cov[8] / ne)};
        for (int k = 0; k < 10; ++k) {
          intervals[2 * k] = values[k] - 1.96 * se[k];
          intervals[2 * k + 1] = values[k] + 1.96 * se[k];
        }
        intervals[0] = std::max(0.0, intervals[0]);
        out.num_params = 10;
      }
    }
  } else {
    for (int blk = 0; blk < B; ++blk) {
      const auto& subset = buckets[static_cast<size_t>(blk)];
      if (static_cast<int>(subset.size()) < kMinBlockSteps) continue;
      const auto f = [&](const std::vector<double>& x) {
        std::copy(x.begin(), x.end(), values.begin() + blk * P);
        b.set_values(idx, values);
        return sum_log_likelihood(b, train, subset);
      };
      std::vector<double> x0(values.begin() + blk * P, values.begin() + (blk + 1) * P), h(P), lo(P, -1e300);
      for (int k = 0; k < P; ++k) h[k] = expression ? std::max(1e-5, 1e-3 * std::abs(x0[k])) : initial_step(effect, k, cov_sd);
      const bool term_scale = effect.kind == EffectKind::Term && effect.form == motion::Form::Scale &&
                              effect.channel != motion::Channel::Odometry && effect.dependency != DependencyType::Heading;
      const bool fraction = effect.dependency != DependencyType::Numeric && effect.dependency != DependencyType::Time &&
                            (effect.kind == EffectKind::Slip || effect.kind == EffectKind::Gain ||
                             effect.kind == EffectKind::Backlash || effect.kind == EffectKind::Scale ||
                             effect.kind == EffectKind::CollisionSlide || term_scale);
      if (fraction) lo[0] = -0.95;
      // A noise sd factor below exp(-3) = 5 % is no physical effect but a level whose residuals happen to repeat
      // (quantised values): the likelihood would grow without bound.
      const bool log_sd = effect.kind == EffectKind::NoiseScale ||
                          (effect.kind == EffectKind::Term && effect.form == motion::Form::Noise &&
                           effect.channel != motion::Channel::Unseen && effect.dependency != DependencyType::Numeric &&
                           effect.dependency != DependencyType::Time && effect.dependency != DependencyType::Expression);
      if (log_sd) lo[0] = -3.0;
      // An unseen noise sd enters squared: zero is a stationary point, so start away from it.
      const bool unseen_noise = effect.kind == EffectKind::Term && effect.form == motion::Form::Noise &&
                                effect.channel == motion::Channel::Unseen;
      if (unseen_noise && !warm_start)
        for (int k = 0; k < P; ++k) x0[k] = 3 * h[k];
      // A mode: weight and sd relative to the base, started as a rare wide kick.
      const bool mode = effect.kind == EffectKind::Term && effect.form == motion::Form::Mode;
      if (mode) {
        if (!warm_start) x0 = {0.05, 3.0};
        h = {0.01, 0.3};
        lo = {0.0, 0.1};
      }
      const NewtonResult r = newton_maximize(f, x0, h, lo, 20);
      std::copy(r.x.begin(), r.x.end(), values.begin() + blk * P);
      if (unseen_noise)
        for (int k = 0; k < P; ++k) values[blk * P + k] = std::abs(values[blk * P + k]);
      if (mode) {  // the likelihood treats a weight beyond 0.5 as 0.5
        values[blk * P] = std::clamp(values[blk * P], 0.0, 0.5);
        values[blk * P + 1] = std::max(values[blk * P + 1], 0.0);
      }
      const auto se = standard_errors(r.hessian);
      for (int k = 0; k < P; ++k) {
        const double v = values[blk * P + k];
        intervals[2 * (blk * P + k)] = unseen_noise ? std::max(0.0, v - 1.96 * se[k]) : v - 1.96 * se[k];
        intervals[2 * (blk * P + k) + 1] = v + 1.96 * se[k];
      }
      out.num_params += P;
    }
  }
  // A knot chosen from the data is one more parameter.
  if (effect.kind == EffectKind::Term && effect.shape != motion::Shape::Linear && out.num_params > 0) ++out.num_params;
  b.set_values(idx, values);
  out.delta_ll = sum_log_likelihood(b, train, out.affected) - base_sum(out.affected);
  effect.values = values;
  effect.intervals = intervals;
  out.effect = effect;
  return out;
}

}  // namespace ans::calib

namespace ans::calib {

std::vector<FittedEffect> refit_sweep(motion::MotionModel& model, size_t first, const StepSet& train) {
  std::vector<FittedEffect> fits;
  for (size_t j = first; j < model.effects.size(); ++j) {
    motion::MotionModel others = model;
    const motion::Effect e = others.effects[j];
    others.effects.erase(others.effects.begin() + static_cast<long>(j));
    const auto ll = step_log_likelihoods(others.bind(train.log->schema), train);
    fits.push_back(fit_effect(others, e, train, ll, true));
    model.effects[j] = fits.back().effect;
  }
  return fits;
}

FitReport fit_model(const motion::MotionModel& base, const std::vector<motion::Effect>& adds, const StepSet& train,
                    int sweeps) {
  FitReport r;
  r.model = base;
  const size_t first = base.effects.size();
  for (const auto& e : adds) {
    const auto ll = step_log_likelihoods(r.model.bind(train.log->schema), train);
    FittedEffect f = fit_effect(r.model, e, train, ll);
    r.model.effects.push_back(f.effect);
    r.fits.push_back(f);
  }
  for (int s = 1; s < sweeps && adds.size() > 1; ++s) r.fits = refit_sweep(r.model, first, train);
  r.model.validate();
  return r;
}

}  // namespace ans::calib
