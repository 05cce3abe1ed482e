#include "calib/screen.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <set>

#include <Eigen/Dense>

namespace ans::calib {

using motion::Channel;
using motion::DependencyType;
using motion::Effect;
using motion::EffectKind;
using motion::Form;
using motion::Shape;

namespace {

struct Probe {
  Channel channel;
  Form form;
  int component;
  double h;                  // finite-difference step (unseen noise: a variance)
  std::vector<double> g, c;  // per step: first and second derivative at zero
  // Mean changes also at a few sizes far from zero (per size, per step: log-likelihood change): under a sharp
  // mixture component the likelihood is flat at zero and a large change (6 % on every turn) rises only where its
  // steps reach that component, which the derivatives cannot see. Gains of constant changes per level only.
  std::vector<std::vector<double>> far;
  std::vector<double> far_size;  // the change of each far entry
};

Effect term(Channel ch, Form f, int comp, uint8_t mask, DependencyType d) {
  Effect e;
  e.kind = EffectKind::Term;
  e.channel = ch;
  e.target = ch == Channel::Odometry ? motion::Target::Odometry : motion::Target::Actuation;
  e.form = f;
  e.component = comp;
  e.actions_mask = mask;
  e.dependency = d;
  return e;
}

std::vector<double> lls_with(const motion::MotionModel& model, const Effect& probe, double value, const StepSet& d) {
  motion::MotionModel m = model;
  Effect e = probe;
  e.values = {value};
  m.effects.push_back(e);
  return step_log_likelihoods(m.bind(d.log->schema), d);
}

// Typical sizes: a tenth of a millimetre, a few hundredths of a degree, a tenth of a percent.
double probe_step(Channel ch, Form f, int comp) {
  if (f == Form::Offset) return comp == 2 ? 5e-4 : 1e-4;
  if (f == Form::Scale) return 1e-3;
  if (ch == Channel::Unseen) return comp == 2 ? 1e-6 : 1e-7;  // variance
  return 0.01;
}

// One dependence: which steps it covers and their basis rows.
struct Basis {
  DependencyType type = DependencyType::None;
  std::string name;
  std::vector<std::string> levels;
  Shape shape = Shape::Linear;
  double knot = 0.0, center = 0.0;
  int k = 1;                       // basis size
  bool diagonal = false;           // level indicators: blocks are independent
  std::vector<int> block;          // per step: level index (-1: not covered)
  std::vector<double> x;           // per step: centred covariate (numeric / time) or heading
};

// Per level (block) of `b` over steps of `mask`: the best gain of the probe's far sizes, or none (empty).
std::vector<double> far_gains(const Basis& b, const Probe& p, const StepSet& d, uint8_t mask, size_t L) {
  if (p.far.empty()) return {};
  std::vector<double> best(L, 0.0);
  std::vector<double> sum(L);
  for (const auto& f : p.far) {
    std::fill(sum.begin(), sum.end(), 0.0);
    for (size_t i = 0; i < d.size(); ++i)
      if (b.block[i] >= 0 && ((mask >> motion::index_of(d.steps[i].action)) & 1u)) sum[static_cast<size_t>(b.block[i])] += f[i];
    for (size_t l = 0; l < L; ++l) best[l] = std::max(best[l], sum[l]);
  }
  return best;
}

// The best gain of a slope alone along a numeric column (zero at its centre, where the constant change is scored
// on its own): each step's log-likelihood change at its own size beta x_i, interpolated between the probe's far
// sizes (and zero), for slopes that take the farthest step to each far size. Under a sharp base component the
// derivatives at zero see nothing of a gain of +-4 % along a battery's voltage, and -H need not even be definite.
// beta: the best slope (0 when none gains).
double far_slope_gain(const Basis& b, const Probe& p, const StepSet& d, uint8_t mask, double& beta_best) {
  beta_best = 0.0;
  if (p.far.empty()) return 0.0;
  std::vector<size_t> order(p.far.size());
  for (size_t j = 0; j < order.size(); ++j) order[j] = j;
  std::sort(order.begin(), order.end(), [&](size_t a, size_t c) { return p.far_size[a] < p.far_size[c]; });
  // The grid: sorted sizes with zero (no change, no gain) in its place; row -1 stands for zero.
  std::vector<double> size;
  std::vector<int> row;
  for (size_t j : order) {
    if (p.far_size[j] > 0.0 && (size.empty() || size.back() < 0.0)) size.push_back(0.0), row.push_back(-1);
    size.push_back(p.far_size[j]);
    row.push_back(static_cast<int>(j));
  }
  double x_far = 0.0;
  std::vector<size_t> steps;
  for (size_t i = 0; i < d.size(); ++i) {
    if (b.block[i] < 0 || !((mask >> motion::index_of(d.steps[i].action)) & 1u)) continue;
    steps.push_back(i);
    x_far = std::max(x_far, std::abs(b.x[i]));
  }
  if (!(x_far > 0.0)) return 0.0;
  const auto value = [&](size_t k, size_t i) { return row[k] < 0 ? 0.0 : p.far[static_cast<size_t>(row[k])][i]; };
  double best = 0.0;
  for (size_t t = 0; t < size.size(); ++t) {
    if (row[t] < 0) continue;
    const double beta = size[t] / x_far;
    double sum = 0.0;
    for (size_t i : steps) {
      const double delta = beta * b.x[i];
      const size_t hi = static_cast<size_t>(std::upper_bound(size.begin(), size.end(), delta) - size.begin());
      if (hi == 0) sum += value(0, i);
      else if (hi == size.size()) sum += value(size.size() - 1, i);
      else {
        const double w = (delta - size[hi - 1]) / (size[hi] - size[hi - 1]);
        sum += (1.0 - w) * value(hi - 1, i) + w * value(hi, i);
      }
    }
    if (sum > best) best = sum, beta_best = beta;
  }
  return best;
}

// Gain of the best-fitting parameters under the quadratic model, over steps of `mask`; for a constant change per
// level, at least what one of the far sizes gains.
// slope_start: where the far slope beat the quadratic model, its slope, for the fit to start from (else 0).
double score(const Basis& b, const Probe& p, const StepSet& d, uint8_t mask, int min_steps, int& params,
             double& slope_start) {
  params = 0;
  slope_start = 0.0;
  const bool one_sided = p.form == Form::Noise && p.channel == Channel::Unseen;
  if (b.diagonal) {
    const size_t L = b.levels.size();
    std::vector<double> g(L, 0.0), c(L, 0.0);
    std::vector<int> n(L, 0);
    for (size_t i = 0; i < d.size(); ++i) {
      if (b.block[i] < 0 || !((mask >> motion::index_of(d.steps[i].action)) & 1u)) continue;
      g[static_cast<size_t>(b.block[i])] += p.g[i];
      c[static_cast<size_t>(b.block[i])] += p.c[i];
      ++n[static_cast<size_t>(b.block[i])];
    }
    const auto far = far_gains(b, p, d, mask, L);
    double gain = 0.0;
    for (size_t l = 0; l < L; ++l) {
      if (n[l] < min_steps || !(c[l] < 0.0)) continue;
      ++params;
      if (one_sided && g[l] <= 0.0) continue;
      gain += std::max(0.5 * g[l] * g[l] / -c[l], far.empty() ? 0.0 : far[l]);
    }
    return gain;
  }
  const int K = b.k;
  assert(K >= 1 && K <= 3);
  // Fixed-size sums: this runs per probe, dependence and action mask over every step.
  double gs[3] = {}, Hs[3][3] = {}, phi[3] = {};
  int n = 0;
  for (size_t i = 0; i < d.size(); ++i) {
    if (b.block[i] < 0 || !((mask >> motion::index_of(d.steps[i].action)) & 1u)) continue;
    const double x = b.x[i];
    switch (b.type) {
      case DependencyType::Numeric:
      case DependencyType::Time:
        if (b.shape == Shape::Linear) {
          phi[0] = 1.0;
          phi[1] = x;
        } else if (b.shape == Shape::Step) {
          phi[0] = x + b.center < b.knot ? 1.0 : 0.0;
          phi[1] = 1.0 - phi[0];
        } else {
          phi[0] = 1.0;
          phi[1] = std::min(x + b.center - b.knot, 0.0);
          phi[2] = std::max(x + b.center - b.knot, 0.0);
        }
        break;
      case DependencyType::Heading:
        phi[0] = std::cos(x);
        phi[1] = std::sin(x);
        break;
      default: phi[0] = 1.0; break;
    }
    for (int r = 0; r < K; ++r) {
      gs[r] += phi[r] * p.g[i];
      for (int c = 0; c <= r; ++c) Hs[r][c] += phi[r] * phi[c] * p.c[i];
    }
    ++n;
  }
  if (n < min_steps * K) return 0.0;
  Eigen::VectorXd g(K);
  Eigen::MatrixXd H(K, K);
  for (int r = 0; r < K; ++r) {
    g[r] = gs[r];
    for (int c = 0; c <= r; ++c) H(r, c) = H(c, r) = Hs[r][c];
  }
  const bool slope = (b.type == DependencyType::Numeric || b.type == DependencyType::Time) && b.shape == Shape::Linear;
  double far_beta = 0.0;
  const double far_slope = slope ? far_slope_gain(b, p, d, mask, far_beta) : 0.0;
  Eigen::LLT<Eigen::MatrixXd> llt(-H);
  if (llt.info() != Eigen::Success) {
    if (!(far_slope > 0.0)) return 0.0;
    params = K;
    slope_start = far_beta;
    return far_slope;
  }
  const Eigen::VectorXd beta = llt.solve(g);
  if (one_sided && beta[0] <= 0.0 && K == 1) return 0.0;
  params = K + (b.shape != Shape::Linear ? 1 : 0);
  const double quadratic = 0.5 * g.dot(beta);
  if (slope) {
    if (far_slope > quadratic) slope_start = far_beta;
    return std::max(quadratic, far_slope);
  }
  if (b.type != DependencyType::None) return quadratic;
  const auto far = far_gains(b, p, d, mask, 1);
  return far.empty() ? quadratic : std::max(quadratic, far[0]);
}

}  // namespace

std::vector<ScreenedCandidate> screen_grammar(const motion::MotionModel& model, const StepSet& train,
                                              const ScreenOptions& opt) {
  const MeasurementLog& log = *train.log;
  const size_t N = train.size();
  const auto base = step_log_likelihoods(model.bind(log.schema), train);
  // Probes along each elementary direction, on every step.
  std::vector<Probe> probes;
  for (Channel ch : {Channel::Seen, Channel::Unseen, Channel::Odometry}) {
    for (int c = 0; c < 3; ++c) probes.push_back({ch, Form::Offset, c, 0, {}, {}, {}, {}});
    // A scale of the heading alone too, of the turns: a gain on the turns (a wrong track width, a gyro's scale
    // error) is + on turn_left and - on turn_right, which no single offset of both is, and a scale of all three
    // components also moves x and y. (x alone is an offset where a step has one commanded length.)
    for (int c : {-1, 2}) probes.push_back({ch, Form::Scale, c, 0, {}, {}, {}, {}});
    for (int c = 0; c < 3; ++c) probes.push_back({ch, Form::Noise, c, 0, {}, {}, {}, {}});
    probes.push_back({ch, Form::Noise, -1, 0, {}, {}, {}, {}});
  }
  for (Probe& p : probes) {
    p.h = probe_step(p.channel, p.form, p.component);
    const Effect e = term(p.channel, p.form, p.component, 7, DependencyType::None);
    p.g.resize(N);
    p.c.resize(N);
    if (p.form == Form::Noise && p.channel == Channel::Unseen) {
      // Variance v >= 0, value = sqrt(v): one-sided differences at 0.
      const auto l1 = lls_with(model, e, std::sqrt(p.h), train), l2 = lls_with(model, e, std::sqrt(2 * p.h), train);
      for (size_t i = 0; i < N; ++i) {
        p.g[i] = (4 * l1[i] - l2[i] - 3 * base[i]) / (2 * p.h);
        p.c[i] = (l2[i] - 2 * l1[i] + base[i]) / (p.h * p.h);
      }
    } else {
      const auto lp = lls_with(model, e, p.h, train), lm = lls_with(model, e, -p.h, train);
      for (size_t i = 0; i < N; ++i) {
        p.g[i] = (lp[i] - lm[i]) / (2 * p.h);
        p.c[i] = (lp[i] - 2 * base[i] + lm[i]) / (p.h * p.h);
      }
    }
    if (p.form == Form::Offset || p.form == Form::Scale) {
      for (double k : {5.0, 10.0, 20.0, 40.0, 70.0, 100.0, 150.0})
        for (double sign : {1.0, -1.0}) {
          auto l = lls_with(model, e, sign * k * p.h, train);
          for (size_t i = 0; i < N; ++i) l[i] = std::isfinite(l[i]) ? l[i] - base[i] : -1e6;
          p.far.push_back(std::move(l));
          p.far_size.push_back(sign * k * p.h);
        }
    }
  }
  // Dependences.
  std::vector<Basis> bases;
  const auto covered_all = [&] { return std::vector<int>(N, 0); };
  {
    Basis b;
    b.block = covered_all();
    b.x.assign(N, 0.0);
    bases.push_back(b);
  }
  for (size_t c = 0; c < log.schema.categorical.size(); ++c) {
    std::set<int32_t> used;
    for (const auto& ctx : train.contexts) used.insert(ctx.categorical_codes[c]);
    Basis b;
    b.type = DependencyType::Categorical;
    b.name = log.schema.categorical[c].name;
    b.diagonal = true;
    std::vector<int> level_of(log.schema.categorical[c].levels.size(), -1);
    for (int32_t code : used)
      if (code >= 0) {
        level_of[static_cast<size_t>(code)] = static_cast<int>(b.levels.size());
        b.levels.push_back(log.schema.categorical[c].levels[static_cast<size_t>(code)]);
      }
    if (b.levels.size() < 2) continue;
    b.block.resize(N);
    for (size_t i = 0; i < N; ++i) {
      const int32_t code = train.contexts[i].categorical_codes[c];
      b.block[i] = code >= 0 ? level_of[static_cast<size_t>(code)] : -1;
    }
    bases.push_back(b);
  }
  const auto numeric_bases = [&](DependencyType type, const std::string& name, const std::vector<double>& v) {
    std::vector<double> finite;
    for (double x : v)
      if (std::isfinite(x)) finite.push_back(x);
    if (finite.size() < 20) return;
    double mean = 0;
    for (double x : finite) mean += x;
    mean /= static_cast<double>(finite.size());
    std::sort(finite.begin(), finite.end());
    if (finite.front() == finite.back()) return;
    Basis b;
    b.type = type;
    b.name = name;
    b.center = mean;
    b.k = 2;
    b.block.resize(N);
    b.x.resize(N);
    for (size_t i = 0; i < N; ++i) {
      b.block[i] = std::isfinite(v[i]) ? 0 : -1;
      b.x[i] = std::isfinite(v[i]) ? v[i] - mean : 0.0;
    }
    bases.push_back(b);
    if (type != DependencyType::Numeric) return;
    for (Shape s : {Shape::Step, Shape::Hinge}) {
      std::set<double> seen;
      for (int q = 0; q < opt.knots; ++q) {
        const double frac = 0.15 + 0.7 * q / std::max(1, opt.knots - 1);
        const double knot = finite[static_cast<size_t>(frac * static_cast<double>(finite.size() - 1))];
        if (!seen.insert(knot).second) continue;
        Basis k = b;
        k.shape = s;
        k.knot = knot;
        k.k = s == Shape::Step ? 2 : 3;
        bases.push_back(k);
      }
    }
  };
  for (size_t c = 0; c < log.schema.numeric.size(); ++c) {
    std::vector<double> v(N);
    for (size_t i = 0; i < N; ++i) v[i] = train.contexts[i].numeric[c];
    numeric_bases(DependencyType::Numeric, log.schema.numeric[c], v);
  }
  if (log.has_t) {
    std::vector<double> v(N);
    for (size_t i = 0; i < N; ++i) v[i] = train.contexts[i].time_s;
    numeric_bases(DependencyType::Time, "", v);
  }
  {
    Basis b;
    b.type = DependencyType::PreviousAction;
    b.levels = {"start", "forward", "turn_left", "turn_right"};
    b.diagonal = true;
    b.block.resize(N);
    for (size_t i = 0; i < N; ++i) {
      const auto prev = train.contexts[i].previous_action;
      b.block[i] = motion::is_move(prev) ? motion::index_of(prev) + 1 : 0;
    }
    bases.push_back(b);
    Basis p;
    p.type = DependencyType::ActionPrevious;
    p.diagonal = true;
    const char* prev_names[] = {"forward", "turn_left", "turn_right", "start"};
    for (int a = 0; a < motion::kNumMoveActions; ++a)
      for (int q = 0; q < 4; ++q)
        p.levels.push_back(std::string(motion::action_name(static_cast<motion::Action>(a))) + " after " + prev_names[q]);
    p.block.resize(N);
    for (size_t i = 0; i < N; ++i) {
      const auto prev = train.contexts[i].previous_action;
      p.block[i] = motion::index_of(train.contexts[i].action) * 4 + (motion::is_move(prev) ? motion::index_of(prev) : 3);
    }
    bases.push_back(p);
  }
  {
    Basis b;
    b.type = DependencyType::Heading;
    b.k = 2;
    b.block = covered_all();
    b.x.resize(N);
    for (size_t i = 0; i < N; ++i) b.x[i] = train.contexts[i].heading_rad;
    bases.push_back(b);
  }
  if (log.has_collided) {
    Basis b;
    b.type = DependencyType::Collided;
    b.block.resize(N);
    b.x.assign(N, 0.0);
    for (size_t i = 0; i < N; ++i) b.block[i] = train.contexts[i].collided ? 0 : -1;
    bases.push_back(b);
  }

  const double ln_n = std::log(static_cast<double>(std::max<size_t>(N, 2)));
  std::vector<ScreenedCandidate> out;
  for (uint8_t mask : {uint8_t{1}, uint8_t{2}, uint8_t{4}, uint8_t{6}, uint8_t{7}}) {
    for (const Basis& b : bases) {
      for (const Probe& p : probes) {
        if (b.type == DependencyType::Heading && p.form == Form::Noise) continue;
        if (heading_scale_on_forward(p.form, p.component, mask)) continue;
        const bool unseen_noise = p.form == Form::Noise && p.channel == Channel::Unseen;
        if (unseen_noise && (b.type == DependencyType::Heading ||
                             ((b.type == DependencyType::Numeric || b.type == DependencyType::Time) && b.shape != Shape::Step)))
          continue;  // an unseen noise sd varies by level or regime, not along a line
        int params = 0;
        double slope_start = 0.0;
        const double gain = score(b, p, train, mask, opt.min_block_steps, params, slope_start);
        if (params == 0) continue;
        ScreenedCandidate c;
        c.effect = term(p.channel, p.form, p.component, mask, b.type);
        c.effect.depends_on = b.name;
        c.effect.shape = b.shape;
        c.effect.knot = b.knot;
        c.effect.center = b.center;
        if (b.type == DependencyType::ActionPrevious) {
          for (const auto& l : b.levels) {
            int a = 0, q = 0;
            motion::parse_action_previous(l, a, q);
            if ((mask >> a) & 1u) c.effect.levels.push_back(l);
          }
        } else {
          c.effect.levels = b.levels;
        }
        c.effect.values.assign(static_cast<size_t>(c.effect.blocks() * c.effect.params_per_block()), 0.0);
        c.approx_gain = gain;
        // A slope the derivatives missed: the fit also starts from it (score_candidates).
        if (slope_start != 0.0) c.effect.values = {0.0, slope_start};
        c.num_params = params;
        c.approx_bic = params * ln_n - 2.0 * gain;
        out.push_back(std::move(c));
      }
    }
  }
  std::sort(out.begin(), out.end(), [](const ScreenedCandidate& a, const ScreenedCandidate& b) { return a.approx_bic < b.approx_bic; });
  return out;
}

}  // namespace ans::calib
