#include "server/motion/bound_model.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <limits>

#include "common/error.h"
#include "common/log.h"
#include "server/motion/unseen_noise.h"

namespace ans::motion {

// Everything the effects do at one step, composed in effect order. The actuation is
// u = A_unseen * (A_seen * u0 + M_seen) + M_unseen with u0 from the base mixture (noise std x act_s); the encoders
// see u_wheel = A_seen * u0 + M_seen; the odometry is u_wheel + e with e = e0 + odo_m + odo_wheel_k * u_wheel + drift.
struct BoundModel::Transforms {
  Vec3 seen_a{1.0, 1.0, 1.0}, unseen_a{1.0, 1.0, 1.0};
  Vec3 seen_m{}, unseen_m{};
  Vec3 act_s{1.0, 1.0, 1.0}, odo_s{1.0, 1.0, 1.0};
  Mat3 unseen_cov{};  // noise added after the unseen transform, the encoders do not see it (base + grammar terms)
  double mode_w = 0.0;  // unseen mode: on this fraction of the steps, extra unseen noise of variance mode_var
  Vec3 mode_var{};
  const Gaussian3* act_extra = nullptr;
  double act_extra_w = 0.0;
  const Gaussian3* odo_extra = nullptr;
  double odo_extra_w = 0.0;
  Vec3 odo_m{};
  Vec3 odo_wheel_k{};
  bool collision_slide = false;
  bool has_unseen_noise() const { return unseen_cov[0] > 0.0 || unseen_cov[4] > 0.0 || unseen_cov[8] > 0.0; }
};

namespace {

std::string lower(std::string_view s) {
  std::string r(s);
  for (char& c : r) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return r;
}

void compose(Vec3& A, Vec3& M, double a, const Vec3& b) {
  for (int i = 0; i < 3; ++i) {
    A[i] *= a;
    M[i] = a * M[i] + b[i];
  }
}

void compose(Vec3& A, Vec3& M, const Vec3& a, const Vec3& b) {
  for (int i = 0; i < 3; ++i) {
    A[i] *= a[i];
    M[i] = a[i] * M[i] + b[i];
  }
}

// The value of a grammar term at this step from its block's parameters p (see effect.h: Shape, Heading).
double term_value(const Effect& e, const double* p, double x, const StepContext& ctx) {
  switch (e.dependency) {
    case DependencyType::Numeric:
    case DependencyType::Time: {
      const double c = x + e.center;  // x is centred; knots are in the covariate's units
      if (e.shape == Shape::Linear) return p[0] + p[1] * x;
      if (e.shape == Shape::Step) return c < e.knot ? p[0] : p[1];
      const double d = c - e.knot;
      return p[0] + p[1] * std::min(d, 0.0) + p[2] * std::max(d, 0.0);
    }
    case DependencyType::Heading: return p[0] * std::cos(ctx.heading_rad) + p[1] * std::sin(ctx.heading_rad);
    default: return p[0];
  }
}

constexpr Vec3 kZero{0.0, 0.0, 0.0};

}  // namespace

int CovariateSchema::numeric_index(std::string_view name) const {
  for (size_t i = 0; i < numeric.size(); ++i)
    if (numeric[i] == name) return static_cast<int>(i);
  return -1;
}

int CovariateSchema::categorical_index(std::string_view name) const {
  for (size_t i = 0; i < categorical.size(); ++i)
    if (categorical[i].name == name) return static_cast<int>(i);
  return -1;
}

void BindOptions::validate() const {
  require(std::isfinite(noise_multiplier) && noise_multiplier >= 0.0, "motion noise multiplier must be >= 0");
}

BoundModel MotionModel::bind(const CovariateSchema& schema) const { return bind(schema, BindOptions{}); }

BoundModel MotionModel::bind(const CovariateSchema& schema, const BindOptions& options) const {
  validate();
  options.validate();
  BoundModel b;
  b.model_ = *this;
  b.noise_multiplier_ = options.noise_multiplier;
  b.bound_.resize(effects.size());
  for (int a = 0; a < kNumMoveActions; ++a) {
    const Mat3 c = actions[a].actuation.covariance();
    for (int k = 0; k < 3; ++k) b.base_sd_[a][k] = std::sqrt(c[k * 4] + actions[a].unseen_cov[k * 4]);
  }
  for (size_t i = 0; i < effects.size(); ++i) {
    const Effect& e = effects[i];
    auto& be = b.bound_[i];
    const auto missing = [&](const std::string& why) {
      if (!options.allow_missing_covariates) throw Error("motion model " + name + ": effect " + e.label() + ": " + why);
      log::warn("motion", "effect ", e.label(), " disabled: ", why);
      be.enabled = false;
    };
    if (e.dependency == DependencyType::Numeric) {
      be.covariate = schema.numeric_index(e.depends_on);
      if (be.covariate < 0) missing("the caller provides no numeric covariate '" + e.depends_on + "'");
    } else if (e.dependency == DependencyType::Categorical) {
      be.covariate = schema.categorical_index(e.depends_on);
      if (be.covariate < 0) {
        missing("the caller provides no categorical covariate '" + e.depends_on + "'");
      } else {
        // Exact matches win; otherwise (Contains) the longest level contained in the value, case-insensitive.
        const auto& values = schema.categorical[be.covariate].levels;
        be.code_block.assign(values.size(), -1);
        for (size_t c = 0; c < values.size(); ++c) {
          const std::string v = lower(values[c]);
          size_t best_len = 0;
          for (size_t l = 0; l < e.levels.size(); ++l) {
            const std::string lv = lower(e.levels[l]);
            if (lv == v) {
              be.code_block[c] = static_cast<int16_t>(l);
              best_len = std::numeric_limits<size_t>::max();
              break;
            }
            if (e.match == LevelMatch::Contains && !lv.empty() && v.find(lv) != std::string::npos &&
                lv.size() > best_len) {
              be.code_block[c] = static_cast<int16_t>(l);
              best_len = lv.size();
            }
          }
        }
      }
    } else if (e.dependency == DependencyType::Expression) {
      try {
        be.expr = std::make_shared<const Expression>(e.expr, e.parameters, schema);
      } catch (const Error& err) {
        missing(err.what());
      }
    } else if (e.dependency == DependencyType::ActionPrevious) {
      be.pair_block.fill(-1);
      for (size_t l = 0; l < e.levels.size(); ++l) {
        int a = 0, p = 0;
        if (!parse_action_previous(lower(e.levels[l]), a, p))
          throw Error("motion model " + name + ": effect " + e.label() + ": bad level '" + e.levels[l] + "'");
        be.pair_block[static_cast<size_t>(a * 4 + p)] = static_cast<int16_t>(l);
      }
    } else if (e.dependency == DependencyType::PreviousAction) {
      for (size_t l = 0; l < e.levels.size(); ++l) {
        const std::string lv = lower(e.levels[l]);
        if (lv == "start" || lv == "stop") be.prev_block[3] = static_cast<int16_t>(l);
        else if (auto a = parse_action(lv); a && is_move(*a)) be.prev_block[index_of(*a)] = static_cast<int16_t>(l);
        else throw Error("motion model " + name + ": effect " + e.label() + ": unknown previous action level '" + e.levels[l] + "'");
      }
    }
    if (e.kind == EffectKind::OdometryDrift && be.enabled) b.drift_effect_ = static_cast<int>(i);
    b.refresh_effect(i);
  }
  return b;
}

void BoundModel::refresh_effect(size_t i) {
  const Effect& e = model_.effects[i];
  auto& be = bound_[i];
  if (e.kind != EffectKind::Mixture) return;
  be.mixture.resize(static_cast<size_t>(e.blocks()));
  for (int blk = 0; blk < e.blocks(); ++blk) {
    const double* p = e.values.data() + blk * 10;
    Gaussian3& g = be.mixture[blk];
    g.weight = p[0];
    g.mean = {p[1], p[2], p[3]};
    g.cov = {p[4], p[5], p[6], p[5], p[7], p[8], p[6], p[8], p[9]};
    if (p[0] > 0.0 && !cholesky3(g.cov, g.chol)) g.weight = 0.0;  // an invalid trial point contributes nothing
    if (g.weight > 0.0) g.log_norm = -0.5 * log_det_from_chol3(g.chol) - 1.5 * 1.8378770664093453;
  }
}

void BoundModel::set_values(size_t effect_index, std::span<const double> values) {
  auto& v = model_.effects[effect_index].values;
  std::copy(values.begin(), values.end(), v.begin());
  refresh_effect(effect_index);
}

bool BoundModel::locate(size_t i, const StepContext& ctx, int& block, double& x) const {
  const Effect& e = model_.effects[i];
  const BoundEffect& be = bound_[i];
  if (!be.enabled || !e.applies_to(ctx.action)) return false;
  block = 0;
  x = 1.0;
  switch (e.dependency) {
    case DependencyType::None:
    case DependencyType::Heading: break;
    case DependencyType::Numeric: {
      const double c = ctx.numeric[static_cast<size_t>(be.covariate)];
      if (!std::isfinite(c)) return false;
      x = c - e.center;
      break;
    }
    case DependencyType::Time: x = ctx.time_s - e.center; break;
    case DependencyType::Categorical: {
      const int32_t code = ctx.categorical_codes[static_cast<size_t>(be.covariate)];
      if (code < 0 || static_cast<size_t>(code) >= be.code_block.size()) return false;
      block = be.code_block[static_cast<size_t>(code)];
      break;
    }
    case DependencyType::PreviousAction:
      block = be.prev_block[is_move(ctx.previous_action) ? index_of(ctx.previous_action) : 3];
      break;
    case DependencyType::ActionPrevious:
      block = be.pair_block[static_cast<size_t>(index_of(ctx.action) * 4 +
                                                (is_move(ctx.previous_action) ? index_of(ctx.previous_action) : 3))];
      break;
    case DependencyType::Collided:
      if (!ctx.collided) return false;
      break;
    case DependencyType::Expression: break;
  }
  return block >= 0;
}

int BoundModel::effect_block(size_t i, const StepContext& ctx) const {
  int block;
  double x;
  return locate(i, ctx, block, x) ? block : -1;
}

BoundModel::Nominal BoundModel::nominal(const StepContext& ctx, const Pose2& true_increment,
                                        const Pose2& odometry_increment) const {
  Transforms t;
  transforms(ctx, t);
  Nominal n;
  const Vec3 u = to_vec(true_increment), o = to_vec(odometry_increment);
  for (int i = 0; i < 3; ++i) {
    const double wheel = (u[i] - t.unseen_m[i]) / t.unseen_a[i];
    n.actuation[i] = (wheel - t.seen_m[i]) / t.seen_a[i];
    double r = o[i] - wheel;
    if (i == 2) r = wrap_angle(r);
    n.odometry[i] = r - t.odo_m[i] - t.odo_wheel_k[i] * wheel;
  }
  n.actuation_scale = t.act_s;
  n.odometry_scale = t.odo_s;
  return n;
}

void BoundModel::transforms(const StepContext& ctx, Transforms& t) const {
  if (is_move(ctx.action)) t.unseen_cov = model_.action(ctx.action).unseen_cov;
  for (size_t i = 0; i < bound_.size(); ++i) {
    const Effect& e = model_.effects[i];
    const BoundEffect& be = bound_[i];
    int block;
    double x;
    if (!locate(i, ctx, block, x)) continue;
    const double* p = e.values.data() + block * e.params_per_block();
    switch (e.kind) {
      case EffectKind::Term: {
        const double f = e.dependency == DependencyType::Expression ? be.expr->eval(ctx, p) : term_value(e, p, x, ctx);
        if (!std::isfinite(f)) break;
        const int c0 = e.component < 0 ? 0 : e.component, c1 = e.component < 0 ? 3 : e.component + 1;
        if (e.form == Form::Offset) {
          Vec3 b{};
          b[static_cast<size_t>(e.component)] = f;
          if (e.channel == Channel::Seen) compose(t.seen_a, t.seen_m, 1.0, b);
          else if (e.channel == Channel::Unseen) compose(t.unseen_a, t.unseen_m, 1.0, b);
          else t.odo_m[static_cast<size_t>(e.component)] += f;
        } else if (e.form == Form::Scale) {
          Vec3 a{1.0, 1.0, 1.0};
          for (int c = c0; c < c1; ++c) a[static_cast<size_t>(c)] = 1.0 + f;
          if (e.channel == Channel::Seen) compose(t.seen_a, t.seen_m, a, kZero);
          else if (e.channel == Channel::Unseen) compose(t.unseen_a, t.unseen_m, a, kZero);
          else for (int c = c0; c < c1; ++c) t.odo_wheel_k[static_cast<size_t>(c)] += f;
        } else if (e.form == Form::Mode) {
          t.mode_w = std::clamp(p[0], 0.0, 0.5);
          const Vec3& sd = base_sd_[static_cast<size_t>(index_of(ctx.action))];
          for (int c = c0; c < c1; ++c) t.mode_var[static_cast<size_t>(c)] += std::pow(p[1] * sd[static_cast<size_t>(c)], 2);
        } else {
          for (int c = c0; c < c1; ++c) {
            if (e.channel == Channel::Seen) t.act_s[static_cast<size_t>(c)] *= std::exp(f);
            else if (e.channel == Channel::Odometry) t.odo_s[static_cast<size_t>(c)] *= std::exp(f);
            else t.unseen_cov[static_cast<size_t>(c * 4)] += f * f;
          }
        }
        break;
      }
      case EffectKind::Slip:
      case EffectKind::Backlash: compose(t.unseen_a, t.unseen_m, 1.0 + p[0] * x, kZero); break;
      case EffectKind::Gain: compose(t.seen_a, t.seen_m, 1.0 + p[0] * x, kZero); break;
      case EffectKind::NoiseScale: {
        Vec3& sc = e.target == Target::Actuation ? t.act_s : t.odo_s;
        for (double& v : sc) v *= std::exp(p[0] * x);
        break;
      }
      case EffectKind::OdometryDrift: break;  // stateful: handled by the callers
      case EffectKind::Slope: {
        const double c = std::cos(ctx.heading_rad), s = std::sin(ctx.heading_rad);
        compose(t.unseen_a, t.unseen_m, 1.0, {c * p[0] + s * p[1], -s * p[0] + c * p[1], 0.0});
        break;
      }
      case EffectKind::CollisionSlide:
        compose(t.unseen_a, t.unseen_m, 1.0 + p[0], kZero);
        for (double& v : t.act_s) v *= std::exp(p[1]);
        t.collision_slide = true;
        break;
      case EffectKind::Bias:
        if (e.target == Target::Actuation) compose(t.seen_a, t.seen_m, 1.0, {p[0], p[1], p[2]});
        else for (int k = 0; k < 3; ++k) t.odo_m[k] += p[k];
        break;
      case EffectKind::Scale:
        if (e.target == Target::Actuation) compose(t.seen_a, t.seen_m, 1.0 + p[0], kZero);
        else for (double& k : t.odo_wheel_k) k += p[0];
        break;
      case EffectKind::Mixture:
        if (be.mixture[block].weight > 0.0) {
          (e.target == Target::Actuation ? t.act_extra : t.odo_extra) = &be.mixture[block];
          (e.target == Target::Actuation ? t.act_extra_w : t.odo_extra_w) = p[0];
        }
        break;
    }
  }
}

void BoundModel::reset_episode(EpisodeState& state, Rng& /*rng*/) const { state = EpisodeState{}; }

Pose2 BoundModel::sample_actuation(const StepContext& ctx, EpisodeState& state, Rng& rng) const {
  if (!is_move(ctx.action)) {
    state.wheel = state.attempted = kZero;
    return {};
  }
  const ActionModel& am = model_.action(ctx.action);
  if (noise_multiplier_ == 0.0) {
    state.wheel = state.attempted = am.command;
    return to_pose(am.command);
  }
  Transforms t;
  transforms(ctx, t);
  const size_t k = am.actuation.draw_component(rng, t.act_extra_w);
  const Gaussian3& g = k < am.actuation.components.size() ? am.actuation.components[k] : *t.act_extra;
  std::normal_distribution<double> n01;
  const Vec3 u0 = g.transform({n01(rng), n01(rng), n01(rng)}, t.act_s);
  Vec3 wheel, u;
  for (int i = 0; i < 3; ++i) {
    wheel[i] = t.seen_a[i] * u0[i] + t.seen_m[i];
    u[i] = t.unseen_a[i] * wheel[i] + t.unseen_m[i];
  }
  if (t.mode_w > 0.0 && std::uniform_real_distribution<double>(0.0, 1.0)(rng) < t.mode_w)
    for (int i = 0; i < 3; ++i) t.unseen_cov[i * 4] += t.mode_var[i];
  if (t.has_unseen_noise()) {
    Mat3 l;
    Mat3 v = t.unseen_cov;
    for (int i = 0; i < 3; ++i) v[i * 4] += 1e-18;  // a zero component stays zero; keeps the factor defined
    if (cholesky3(v, l)) {
      const Vec3 z{n01(rng), n01(rng), n01(rng)};
      u[0] += l[0] * z[0];
      u[1] += l[3] * z[0] + l[4] * z[1];
      u[2] += l[6] * z[0] + l[7] * z[1] + l[8] * z[2];
    }
  }
  const double nm = noise_multiplier_;
  for (int i = 0; i < 3; ++i) {
    wheel[i] = am.command[i] + nm * (wheel[i] - am.command[i]);
    u[i] = am.command[i] + nm * (u[i] - am.command[i]);
  }
  state.wheel = wheel;
  state.attempted = u;
  return to_pose(u);
}

Pose2 BoundModel::sample_odometry(const StepContext& ctx, const Pose2& true_increment, EpisodeState& state,
                                  Rng& rng) const {
  if (!is_move(ctx.action)) return {};
  const ActionModel& am = model_.action(ctx.action);
  if (noise_multiplier_ == 0.0) return true_increment;
  Transforms t;
  transforms(ctx, t);
  std::normal_distribution<double> n01;
  const size_t k = am.odometry.draw_component(rng, t.odo_extra_w);
  const Gaussian3& g = k < am.odometry.components.size() ? am.odometry.components[k] : *t.odo_extra;
  const Vec3 e0 = g.transform({n01(rng), n01(rng), n01(rng)}, t.odo_s);
  const bool drift_here = drift_effect_ >= 0 && model_.effects[static_cast<size_t>(drift_effect_)].applies_to(ctx.action);
  if (drift_here) {
    const auto& q = model_.effects[static_cast<size_t>(drift_effect_)].values;
    for (int i = 0; i < 3; ++i) state.drift[i] += q[i] * n01(rng);
  }
  // The encoders see the true motion plus what the unseen effects took away; a blocked robot with a
  // collision_slide effect keeps its wheels turning, so they report the whole attempted wheel motion.
  const Vec3 tru = to_vec(true_increment);
  Vec3 base;
  for (int i = 0; i < 3; ++i)
    base[i] = (ctx.collided && t.collision_slide) ? state.wheel[i] : tru[i] + state.wheel[i] - state.attempted[i];
  Vec3 o;
  const double nm = noise_multiplier_;
  for (int i = 0; i < 3; ++i) {
    const double white = drift_here ? model_.effects[static_cast<size_t>(drift_effect_)].values[3 + i] * n01(rng) : 0.0;
    const double err = e0[i] + t.odo_m[i] + t.odo_wheel_k[i] * state.wheel[i] + (drift_here ? state.drift[i] : 0.0) + white;
    o[i] = base[i] + nm * err;
  }
  return to_pose(o);
}

StepLogLik BoundModel::log_likelihood(const StepContext& ctx, const Pose2& true_increment,
                                      const Pose2& odometry_increment, EpisodeState& state) const {
  Transforms t;
  transforms(ctx, t);
  if (!(t.mode_w > 0.0)) return likelihood(ctx, t, true_increment, odometry_increment, state);
  // An unseen mode: the step is a mixture of without and with the kick. The drift filter (if any) follows the
  // branch without it.
  EpisodeState kicked = state;
  const StepLogLik l0 = likelihood(ctx, t, true_increment, odometry_increment, state);
  for (int i = 0; i < 3; ++i) t.unseen_cov[i * 4] += t.mode_var[i];
  const StepLogLik l1 = likelihood(ctx, t, true_increment, odometry_increment, kicked);
  const double lw0 = std::log1p(-t.mode_w), lw1 = std::log(t.mode_w);
  const double a[2] = {lw0 + l0.actuation, lw1 + l1.actuation}, j[2] = {lw0 + l0.total(), lw1 + l1.total()};
  StepLogLik ll;
  ll.actuation = log_sum_exp(a, 2);
  ll.odometry = log_sum_exp(j, 2) - ll.actuation;
  return ll;
}

StepLogLik BoundModel::likelihood(const StepContext& ctx, const Transforms& t, const Pose2& true_increment,
                                  const Pose2& odometry_increment, EpisodeState& state) const {
  const ActionModel& am = model_.action(ctx.action);
  StepLogLik ll;
  const Vec3 u = to_vec(true_increment);
  double abs_det = 1.0;
  for (int i = 0; i < 3; ++i) {
    const double A = t.unseen_a[i] * t.seen_a[i];
    if (!(std::abs(A) > 1e-9) || !(std::abs(t.unseen_a[i]) > 1e-9)) return {-1e12, -1e12};
    abs_det *= std::abs(A);
  }
  const double log_abs_det = std::log(abs_det);
  Vec3 u0, wheel;
  for (int i = 0; i < 3; ++i) {
    wheel[i] = (u[i] - t.unseen_m[i]) / t.unseen_a[i];
    u0[i] = (wheel[i] - t.seen_m[i]) / t.seen_a[i];
  }
  const Vec3 o = to_vec(odometry_increment);
  Vec3 y;  // the base odometry error e0 (+ drift)
  for (int i = 0; i < 3; ++i) {
    double r = o[i] - wheel[i];
    if (i == 2) r = wrap_angle(r);
    y[i] = r - t.odo_m[i] - t.odo_wheel_k[i] * wheel[i];
  }
  const bool drift_here = drift_effect_ >= 0 && model_.effects[static_cast<size_t>(drift_effect_)].applies_to(ctx.action);
  // Unseen noise eta in u: the base actuation is u0 - eta / (A_unseen A_seen), the base odometry error
  // y + (1 + k) eta / A_unseen.
  Vec3 d1, d2;
  Mat3 cov_eta;  // of eta' = eta / A_unseen
  for (int i = 0; i < 3; ++i) {
    d1[i] = 1.0 / t.seen_a[i];
    d2[i] = 1.0 + t.odo_wheel_k[i];
    for (int k = 0; k < 3; ++k) cov_eta[i * 3 + k] = t.unseen_cov[i * 3 + k] / (t.unseen_a[i] * t.unseen_a[k]);
  }
  if (t.has_unseen_noise() && !drift_here) {
    const JointLogLik j = unseen_noise_log_likelihood({&am.actuation, t.act_s, t.act_extra, t.act_extra_w},
                                                      {&am.odometry, t.odo_s, t.odo_extra, t.odo_extra_w}, u0, y, d1,
                                                      d2, cov_eta);
    ll.actuation = j.actuation - log_abs_det;
    ll.odometry = j.total - j.actuation;
    return ll;
  }
  ll.actuation = am.actuation.log_pdf(u0, t.act_s, t.act_extra, t.act_extra_w) - log_abs_det;
  if (!drift_here) {
    ll.odometry = am.odometry.log_pdf(y, t.odo_s, t.odo_extra, t.odo_extra_w);
    return ll;
  }
  // Assumed-density filter over the random walk: predict, score each component with the drift uncertainty
  // added to its covariance, then moment-match the posterior back to one Gaussian.
  const auto& q = model_.effects[static_cast<size_t>(drift_effect_)].values;
  Mat3& P = state.drift_cov;
  for (int i = 0; i < 3; ++i) P[i * 4] += q[i] * q[i];
  std::array<double, 17 * 17> logw;
  std::array<Vec3, 17 * 17> dpost;
  std::array<Mat3, 17 * 17> ppost;
  size_t n = 0;
  // Scores one component of the odometry error (covariance already scaled) with the drift uncertainty added.
  const auto score = [&](const Vec3& mean_y, const Mat3& cov_y, double log_w) {
    Mat3 S, Si;
    for (int k = 0; k < 9; ++k) S[k] = cov_y[k] + P[k];
    for (int i = 0; i < 3; ++i) S[i * 4] += q[3 + i] * q[3 + i];  // the drift effect's white noise
    double ld;
    if (!inverse_spd3(S, Si, ld)) return;
    Vec3 d;
    for (int i = 0; i < 3; ++i) d[i] = y[i] - mean_y[i] - state.drift_mean[i];
    double m2 = 0.0;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) m2 += d[i] * Si[i * 3 + j] * d[j];
    logw[n] = log_w - 0.5 * ld - 1.5 * 1.8378770664093453 - 0.5 * m2;
    Mat3 K{};  // P S^-1
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        for (int k = 0; k < 3; ++k) K[i * 3 + j] += P[i * 3 + k] * Si[k * 3 + j];
    for (int i = 0; i < 3; ++i) {
      dpost[n][i] = state.drift_mean[i];
      for (int j = 0; j < 3; ++j) dpost[n][i] += K[i * 3 + j] * d[j];
    }
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) {
        double kp = 0.0;
        for (int k = 0; k < 3; ++k) kp += K[i * 3 + k] * P[k * 3 + j];
        ppost[n][i * 3 + j] = P[i * 3 + j] - kp;
      }
    ++n;
  };
  if (t.has_unseen_noise()) {
    // The odometry error given the actuation: the unseen noise couples them (unseen_noise.h).
    std::array<ConditionalComponent, 17 * 17> cond;
    double log_px;
    const int nc = conditional_odometry({&am.actuation, t.act_s, t.act_extra, t.act_extra_w},
                                        {&am.odometry, t.odo_s, t.odo_extra, t.odo_extra_w}, u0, d1, d2, cov_eta,
                                        cond.data(), log_px);
    ll.actuation = log_px - log_abs_det;
    for (int k = 0; k < nc; ++k) score(cond[static_cast<size_t>(k)].mean, cond[static_cast<size_t>(k)].cov, cond[static_cast<size_t>(k)].log_w);
  } else {
    const double keep = t.odo_extra ? 1.0 - t.odo_extra_w : 1.0;
    const auto scaled = [&](const Gaussian3& g) {
      Mat3 c;
      for (int k = 0; k < 9; ++k) c[k] = g.cov[k] * t.odo_s[k / 3] * t.odo_s[k % 3];
      return c;
    };
    for (const auto& g : am.odometry.components) score(g.mean, scaled(g), std::log(g.weight * keep));
    if (t.odo_extra && t.odo_extra_w > 0.0) score(t.odo_extra->mean, scaled(*t.odo_extra), std::log(t.odo_extra_w));
  }
  if (n == 0) return {ll.actuation, -1e12};
  ll.odometry = log_sum_exp(logw.data(), n);
  Vec3 mean{};
  for (size_t k = 0; k < n; ++k) {
    const double r = std::exp(logw[k] - ll.odometry);
    logw[k] = r;
    for (int i = 0; i < 3; ++i) mean[i] += r * dpost[k][i];
  }
  Mat3 cov{};
  for (size_t k = 0; k < n; ++k)
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        cov[i * 3 + j] += logw[k] * (ppost[k][i * 3 + j] + (dpost[k][i] - mean[i]) * (dpost[k][j] - mean[j]));
  state.drift_mean = mean;
  state.drift_cov = cov;
  return ll;
}

StepMoments BoundModel::moments(const StepContext& ctx, const Pose2& true_increment) const {
  const ActionModel& am = model_.action(ctx.action);
  Transforms t;
  transforms(ctx, t);
  StepMoments m;
  const auto mix = [](const Gmm3& g, const Gaussian3* extra, double w, Vec3& mean, Mat3& cov, const Vec3& s) {
    Gmm3 tmp;  // not the step API: calib reporting only
    tmp.components = g.components;
    for (auto& c : tmp.components) c.weight *= extra ? 1.0 - w : 1.0;
    if (extra && w > 0.0) {
      Gaussian3 e = *extra;
      e.weight = w;
      tmp.components.push_back(e);
    }
    for (auto& c : tmp.components)
      for (int k = 0; k < 9; ++k) c.cov[k] *= s[k / 3] * s[k % 3];
    mean = tmp.mean();
    cov = tmp.covariance();
  };
  Vec3 m0;
  Mat3 c0;
  mix(am.actuation, t.act_extra, t.act_extra_w, m0, c0, t.act_s);
  Vec3 A;
  for (int i = 0; i < 3; ++i) {
    A[i] = t.unseen_a[i] * t.seen_a[i];
    m.actuation_mean[i] = A[i] * m0[i] + t.unseen_a[i] * t.seen_m[i] + t.unseen_m[i];
  }
  for (int k = 0; k < 9; ++k) m.actuation_cov[k] = A[k / 3] * A[k % 3] * c0[k];
  for (int k = 0; k < 9; ++k) m.actuation_cov[k] += t.unseen_cov[k];
  for (int i = 0; i < 3; ++i) m.actuation_cov[i * 4] += t.mode_w * t.mode_var[i];
  const Vec3 u = to_vec(true_increment);
  Vec3 e0;
  Mat3 ce;
  mix(am.odometry, t.odo_extra, t.odo_extra_w, e0, ce, t.odo_s);
  for (int i = 0; i < 3; ++i) {
    const double wheel = (u[i] - t.unseen_m[i]) / t.unseen_a[i];
    m.odometry_error_mean[i] = wheel - u[i] + e0[i] + t.odo_m[i] + t.odo_wheel_k[i] * wheel;
    // Given the true increment, the unseen noise makes the wheel motion uncertain (its conditional share).
    for (int k = 0; k < 3; ++k) ce[i * 3 + k] += t.unseen_cov[i * 3 + k] / (t.unseen_a[i] * t.unseen_a[k]);
  }
  if (drift_effect_ >= 0 && model_.effects[static_cast<size_t>(drift_effect_)].applies_to(ctx.action)) {
    // Unconditional drift variance is unknown without the episode history; report the per-step part only.
    const auto& q = model_.effects[static_cast<size_t>(drift_effect_)].values;
    for (int i = 0; i < 3; ++i) ce[i * 4] += q[i] * q[i] + q[3 + i] * q[3 + i];
  }
  m.odometry_error_cov = ce;
  return m;
}

}  // namespace ans::motion
