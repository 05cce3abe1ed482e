#include "calib/refine.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "calib/screen.h"

namespace ans::calib {

using motion::Channel;
using motion::DependencyType;
using motion::Effect;

Effect without_dependence(const Effect& e) {
  Effect flat = e;
  flat.dependency = DependencyType::None;
  flat.depends_on.clear();
  flat.levels.clear();
  flat.shape = motion::Shape::Linear;
  flat.knot = flat.center = 0.0;
  flat.values.assign(static_cast<size_t>(flat.params_per_block()), 0.0);
  return flat;
}

namespace {

bool mean_term(const Effect& e) {
  return e.kind == motion::EffectKind::Term && (e.form == motion::Form::Offset || e.form == motion::Form::Scale);
}

void set_channel(Effect& e, Channel ch) {
  e.channel = ch;
  e.target = ch == Channel::Odometry ? motion::Target::Odometry : motion::Target::Actuation;
}

Effect zeroed(Effect e) {
  e.values.assign(static_cast<size_t>(e.blocks() * e.params_per_block()), 0.0);
  e.intervals.clear();
  return e;
}

// A constant scale of every component on `mask`, in `ch`.
Effect constant_scale(Channel ch, uint8_t mask) {
  Effect e;
  e.kind = motion::EffectKind::Term;
  set_channel(e, ch);
  e.form = motion::Form::Scale;
  e.component = -1;
  e.actions_mask = mask;
  return zeroed(e);
}

// BIC of `model` + `a` + `b` fitted jointly, over `model` (base_train: its step log-likelihoods).
double joint_bic(const motion::MotionModel& model, const Effect& a, const Effect& b, const StepSet& train,
                 const std::vector<double>& base_train) {
  const FitReport r = fit_model(model, {a, b}, train, 2);
  const auto ll = step_log_likelihoods(r.model.bind(train.log->schema), train);
  double gain = 0.0;
  for (size_t k = 0; k < ll.size(); ++k) gain += ll[k] - base_train[k];
  const double ln_n = std::log(static_cast<double>(std::max<size_t>(train.size(), 2)));
  return (r.fits[0].num_params + r.fits[1].num_params) * ln_n - 2.0 * gain;
}

}  // namespace

std::optional<Candidate> simpler_first(const motion::MotionModel& model, const Candidate& pick,
                                       const std::vector<Candidate>& cands, const StepSet& train,
                                       const StepSet& heldout, const std::vector<double>& base_train,
                                       const std::vector<double>& base_held, const DiagnoseOptions& opt) {
  const Effect& p = pick.fit.effect;
  if (!mean_term(p) || (p.dependency != DependencyType::Categorical && p.dependency != DependencyType::PreviousAction &&
                        p.dependency != DependencyType::ActionPrevious))
    return std::nullopt;
  std::vector<Candidate> options;
  {
    const Effect flat = without_dependence(p);
    FittedEffect best;
    best.delta_ll = -1e300;
    // Flat in any channel; an offset also as a scale (turning left and right, a scale has opposite offsets).
    for (bool scale : {false, true}) {
      if (scale && flat.form != motion::Form::Offset) continue;
      Effect f0 = flat;
      if (scale) f0.form = motion::Form::Scale;
      for (Channel ch : {Channel::Seen, Channel::Unseen, Channel::Odometry}) {
        set_channel(f0, ch);
        FittedEffect f = fit_effect(model, f0, train, base_train);
        if (f.delta_ll > best.delta_ll) best = std::move(f);
      }
    }
    options.push_back(score_fitted(model, best, train, heldout, base_train, base_held, opt));
  }
  const Candidate* grammar = nullptr;
  for (const Candidate& c : cands) {
    const Effect& e = c.fit.effect;
    // The same change on fewer actions or components: what the pick changes, not a second change beside it.
    if (!c.significant || !mean_term(e) || e.dependency != DependencyType::None ||
        (e.actions_mask & ~p.actions_mask) != 0 || (p.component >= 0 && e.component != p.component))
      continue;
    if (!grammar || c.delta_bic < grammar->delta_bic) grammar = &c;
  }
  if (grammar && grammar->fit.effect.label() != options[0].fit.effect.label()) options.push_back(*grammar);
  // Two rungs ahead: the level change then the flat one, against the flat one then the level change, each
  // sequence scored by BIC over the rungs that are significant (a second rung that adds nothing costs nothing).
  const double ln_n = std::log(static_cast<double>(std::max<size_t>(train.size(), 2)));
  // The second rung is the best of `twos` by BIC.
  const auto score = [&](const FittedEffect& one, const std::vector<Effect>& twos) {
    motion::MotionModel m = model;
    m.effects.push_back(one.effect);
    const auto ll = step_log_likelihoods(m.bind(train.log->schema), train);
    double best_two = 0.0, two_params = 0.0;
    for (const Effect& two : twos) {
      const FittedEffect f = fit_effect(m, zeroed(two), train, ll);
      const double bic = f.num_params * ln_n - 2.0 * f.delta_ll;
      if (bic < opt.bic_threshold && f.delta_ll - 0.5 * f.num_params * ln_n > best_two - 0.5 * two_params * ln_n)
        best_two = f.delta_ll, two_params = f.num_params;
    }
    return one.delta_ll + best_two - 0.5 * (one.num_params + two_params) * ln_n;
  };
  std::optional<Candidate> chosen;
  double chosen_score = -std::numeric_limits<double>::infinity();
  for (Candidate& s : options) {
    if (!s.significant || s.fit.delta_ll < 0.25 * pick.fit.delta_ll) continue;
    // After the constant change, the level change again, or a constant change of the rest of its actions.
    std::vector<Effect> after{p};
    const uint8_t rest = p.actions_mask & static_cast<uint8_t>(~s.fit.effect.actions_mask);
    if (rest)
      for (int ch = 0; ch < 3; ++ch) after.push_back(constant_scale(static_cast<Channel>(ch), rest));
    const double first = score(s.fit, after);
    // The two sequences end as nearly the same model; the level change first is ahead by the constant's one
    // parameter whenever a level change remains after it. A constant that alone holds two thirds of the level
    // change's gain is the simpler sufficient cause there (one track width, not a gain per previous action).
    const double tie = s.fit.delta_ll >= 2.0 / 3.0 * pick.fit.delta_ll ? 0.5 * ln_n + 1.0 : 0.0;
    if (first + tie > score(pick.fit, {s.fit.effect}) && first > chosen_score) {
      chosen_score = first;
      chosen = std::move(s);
    }
  }
  return chosen;
}

std::optional<Candidate> flat_unless_dependence_holds(const motion::MotionModel& model, const Candidate& pick,
                                                      const StepSet& train, const StepSet& heldout,
                                                      const std::vector<double>& base_train,
                                                      const std::vector<double>& base_held,
                                                      const DiagnoseOptions& opt) {
  const Effect& p = pick.fit.effect;
  if (p.kind != motion::EffectKind::Term || p.dependency == DependencyType::None) return std::nullopt;
  Candidate flat =
      score_fitted(model, fit_effect(model, without_dependence(p), train, base_train), train, heldout, base_train,
                   base_held, opt);
  if (!flat.significant) return std::nullopt;
  const double held_steps = static_cast<double>(heldout.size());
  const double dependence_gain =
      (flat.heldout_delta_nll_per_step - pick.heldout_delta_nll_per_step) * held_steps;
  if (dependence_gain > pick.fit.num_params - flat.fit.num_params) return std::nullopt;
  return flat;
}

std::optional<Candidate> widen(const motion::MotionModel& model, const Candidate& pick, const StepSet& train,
                               const StepSet& heldout, const std::vector<double>& base_train,
                               const std::vector<double>& base_held, const DiagnoseOptions& opt, double margin_bic) {
  const Effect& p0 = pick.fit.effect;
  if (p0.kind != motion::EffectKind::Term || p0.actions_mask == 7 ||
      p0.dependency == motion::DependencyType::ActionPrevious)
    return std::nullopt;
  // An offset of forward's x is a scale there (one step length); as a scale it can also cover the turns.
  const bool as_scale = p0.form == motion::Form::Offset && p0.component == 0 && p0.actions_mask == 1;
  std::optional<Candidate> best;
  double best_bic = pick.delta_bic;
  for (uint8_t mask : {uint8_t{6}, uint8_t{7}}) {
    if ((mask & p0.actions_mask) != p0.actions_mask || mask == p0.actions_mask) continue;
    if (heading_scale_on_forward(p0.form, p0.component, mask)) continue;
    const uint8_t added = mask & static_cast<uint8_t>(~p0.actions_mask);
    // The narrow pick beside a constant change of the added actions, at its best channel (once per mask, when
    // a wider version is significant at all).
    std::optional<double> narrow;
    for (bool scale : {false, true}) {
      if (scale && !as_scale) continue;
      Effect e = p0;
      e.actions_mask = mask;
      if (scale) {
        e.form = motion::Form::Scale;
        e.component = -1;
      }
      e = zeroed(e);
      Candidate c = score_fitted(model, fit_effect(model, e, train, base_train), train, heldout, base_train, base_held,
                                 opt);
      if (!c.significant) continue;
      bool better = c.delta_bic < best_bic - margin_bic;
      // Beside a constant change of the added actions, each in its best channel: wider wins by the margin.
      const auto best_beside = [&](const Effect& x) {
        double b = std::numeric_limits<double>::infinity();
        for (int ch = 0; ch < 3; ++ch)
          b = std::min(b, joint_bic(model, x, constant_scale(static_cast<Channel>(ch), added), train, base_train));
        return b;
      };
      if (!narrow) narrow = best_beside(zeroed(p0));
      better = better || best_beside(e) < *narrow - margin_bic;
      if (better) {
        best_bic = std::min(best_bic, c.delta_bic);
        best = std::move(c);
      }
    }
  }
  return best;
}

std::array<double, 3> channel_gains_refitted(const motion::MotionModel& model, size_t first, const ChannelEvidence& ev,
                                             const StepSet& train, int sweeps) {
  const auto& schema = train.log->schema;
  const auto total = [&](const motion::MotionModel& m) {
    const auto ll = step_log_likelihoods(m.bind(schema), train);
    return std::accumulate(ll.begin(), ll.end(), 0.0);
  };
  const double base = total(model);
  std::array<double, 3> gains{};
  for (int c = 0; c < 3; ++c) {
    // A channel the change has no version in (a mode is unseen only) gains nothing.
    if (ev.fits[c].effect.values.empty()) {
      gains[static_cast<size_t>(c)] = -std::numeric_limits<double>::infinity();
      continue;
    }
    motion::MotionModel m = model;
    m.effects.push_back(ev.fits[c].effect);
    for (int s = 0; s < sweeps; ++s) refit_sweep(m, first, train);
    gains[static_cast<size_t>(c)] = total(m) - base;
  }
  return gains;
}

}  // namespace ans::calib
