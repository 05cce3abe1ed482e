#include "calib/diagnose.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <numeric>
#include <optional>
#include <set>
#include <sstream>
#include <thread>

#include <nlohmann/json.hpp>

#include "calib/metrics.h"
#include "calib/screen.h"
#include "calib/refine.h"
#include "common/error.h"
#include "common/log.h"

namespace ans::calib {

using motion::DependencyType;
using motion::Effect;
using motion::EffectKind;
using motion::Target;

void DiagnoseOptions::validate() const {
  require(max_effects >= 0 && max_effects <= 10, "diagnose: max effects must be in [0, 10]");
  require(refit_sweeps >= 1 && refit_sweeps <= 20, "diagnose: refit sweeps must be in [1, 20]");
  require(threads >= 1 && threads <= 64, "diagnose: threads must be in [1, 64]");
  require(indistinguishable_bic >= 0, "diagnose: indistinguishable BIC margin must be >= 0");
}

namespace {

std::string dependency_key(const Effect& e) {
  const auto j = e.to_json();
  return j["depends_on"].is_null() ? std::string("none") : j["depends_on"].get<std::string>();
}

// What a candidate claims physically, for ties: the channel, whether the mean or the spread changes, and what
// it depends on (an offset of the main component and a scale cannot be told apart with one step length).
std::string claim_key(const Effect& e) {
  if (e.kind != EffectKind::Term) return std::string(motion::effect_name(e.kind)) + "|" + dependency_key(e);
  const char* family = e.form == motion::Form::Noise ? "noise" : e.form == motion::Form::Mode ? "mode" : "mean";
  return std::string(motion::channel_name(e.channel)) + "|" + family + "|" + dependency_key(e);
}

double nll_per_step(const std::vector<double>& ll) {
  return ll.empty() ? 0.0 : -std::accumulate(ll.begin(), ll.end(), 0.0) / static_cast<double>(ll.size());
}

}  // namespace

nlohmann::json Candidate::to_json() const {
  nlohmann::json j;
  const auto spec = fit.effect.to_json();
  j["effect"] = spec["effect"];
  j["target"] = spec["target"];
  j["actions"] = spec["actions"];
  j["depends_on"] = spec["depends_on"];
  j["label"] = fit.effect.label();
  const std::string named = fit.effect.named_as();
  if (!named.empty()) j["named_as"] = named;
  j["delta_bic"] = delta_bic;
  j["train_delta_log_likelihood"] = fit.delta_ll;
  j["weighed_delta_log_likelihood"] = weighed_delta_ll;
  j["weighed_delta_bic"] = weighed_delta_bic;
  j["num_params"] = fit.num_params;
  j["heldout_delta_nll_per_step"] = heldout_delta_nll_per_step;
  j["significant"] = significant;
  j["explanation"] = spec["explanation"];
  if (spec.contains("channel")) {
    j["channel"] = spec["channel"];
    j["form"] = spec["form"];
    j["component"] = spec["component"];
  }
  j["spec"] = spec;
  return j;
}

std::vector<Effect> candidate_effects(const motion::MotionModel& model, const StepSet& train, const DiagnoseOptions& opt) {
  const MeasurementLog& log = *train.log;
  std::vector<Effect> out;
  const auto make = [](EffectKind k, Target t, uint8_t mask, DependencyType d) {
    Effect e;
    e.kind = k;
    e.target = t;
    e.actions_mask = mask;
    e.dependency = d;
    return e;
  };
  // Named effects the grammar does not cover: a world-frame drift, the blocked-step slide, an extra noise mode,
  // a random-walk odometry bias.
  for (uint8_t g : {uint8_t{1}, uint8_t{2}, uint8_t{4}, uint8_t{6}, uint8_t{7}}) {
    out.push_back(make(EffectKind::Slope, Target::Actuation, g, DependencyType::Heading));
    if (log.has_collided) out.push_back(make(EffectKind::CollisionSlide, Target::Actuation, g, DependencyType::Collided));
    if (g == 1 || g == 2 || g == 4)
      for (Target t : {Target::Actuation, Target::Odometry}) out.push_back(make(EffectKind::Mixture, t, g, DependencyType::None));
  }
  // A model holds at most one drift (MotionModel::validate): none is offered beside one already there.
  const bool has_drift = std::any_of(model.effects.begin(), model.effects.end(),
                                     [](const Effect& e) { return e.kind == EffectKind::OdometryDrift; });
  if (!has_drift) out.push_back(make(EffectKind::OdometryDrift, Target::Odometry, 7, DependencyType::None));
  for (auto& e : out) e.values.assign(static_cast<size_t>(e.blocks() * e.params_per_block()), 0.0);
  // The grammar, screened by score tests: the best overall and the best mean and spread change of each dependence.
  const auto screened = screen_grammar(model, train);
  std::set<std::string> per_dependence;
  for (size_t i = 0; i < screened.size(); ++i) {
    const Effect& e = screened[i].effect;
    const bool top = static_cast<int>(i) < opt.screen_top;
    // A change of the mean and one of the spread are different claims: keep the best of each per dependence.
    const bool first_of_dependence =
        per_dependence.insert(dependency_key(e) + (e.form == motion::Form::Noise ? "|noise" : "|mean")).second;
    if (top || first_of_dependence) out.push_back(e);
    // An unseen spread change by level may be a rare kick instead (a bump): its mode variant beside it.
    if ((top || first_of_dependence) && e.channel == motion::Channel::Unseen && e.form == motion::Form::Noise &&
        e.dependency != DependencyType::Numeric && e.dependency != DependencyType::Time) {
      Effect m = e;
      m.form = motion::Form::Mode;
      m.values.assign(static_cast<size_t>(m.blocks() * m.params_per_block()), 0.0);
      out.push_back(m);
    }
  }
  return out;
}

namespace {

// 1 + n_t / n_b for a change fitted on n_t train steps of actions whose base was fitted on n_b steps; 1 where any
// of them is taken as exact.
double base_error_factor(const motion::MotionModel& model, const FittedEffect& fit) {
  long long n_b = 0;
  for (int a = 0; a < motion::kNumMoveActions; ++a) {
    if (!fit.effect.applies_to(static_cast<motion::Action>(a))) continue;
    const int n = model.actions[static_cast<size_t>(a)].fitted_on_steps;
    if (n <= 0) return 1.0;
    n_b += n;
  }
  return n_b > 0 ? 1.0 + static_cast<double>(fit.affected.size()) / static_cast<double>(n_b) : 1.0;
}

// The train gain left once the base's own error is allowed for. A term's constant part (its fit without the
// dependence) is what a base error can fake, so only that share is deflated; a covariate's slope or levels'
// differences keep their full weight. An extra mode can fake a mis-chosen number of components: deflated whole.
// Drifts, slopes over heading and collision slides have no counterpart in the base.
double weighed_gain(const motion::MotionModel& model, const FittedEffect& fit, const StepSet& train,
                    const std::vector<double>& base_train, const DiagnoseOptions& opt) {
  if (!opt.base_uncertainty || fit.delta_ll <= 0) return fit.delta_ll;
  const double f = base_error_factor(model, fit);
  if (f <= 1.0) return fit.delta_ll;
  if (fit.effect.kind == EffectKind::Mixture) return fit.delta_ll / f;
  // A user's expression is a hypothesis of its own, not a search over the grammar.
  if (fit.effect.kind != EffectKind::Term || fit.effect.dependency == DependencyType::Expression) return fit.delta_ll;
  double flat_gain = fit.delta_ll, f_flat = f;
  if (fit.effect.dependency != DependencyType::None) {
    const FittedEffect ff = fit_effect(model, without_dependence(fit.effect), train, base_train);
    flat_gain = std::max(0.0, ff.delta_ll);
    f_flat = base_error_factor(model, ff);
  }
  return fit.delta_ll - (1.0 - 1.0 / f_flat) * std::min(fit.delta_ll, flat_gain);
}

}  // namespace

Candidate score_fitted(const motion::MotionModel& model, FittedEffect fit, const StepSet& train, const StepSet& heldout,
                       const std::vector<double>& base_train, const std::vector<double>& base_held,
                       const DiagnoseOptions& opt) {
  Candidate c;
  c.fit = std::move(fit);
  const double n = static_cast<double>(std::max<size_t>(train.size(), 2));
  c.delta_bic = c.fit.num_params * std::log(n) - 2.0 * c.fit.delta_ll;
  // Significance against the base's own error; the ranking of significant candidates keeps the raw gain (the
  // allowance is for whether something is there, not for which of two real explanations is better).
  c.weighed_delta_ll = weighed_gain(model, c.fit, train, base_train, opt);
  c.weighed_delta_bic = c.fit.num_params * std::log(n) - 2.0 * c.weighed_delta_ll;
  motion::MotionModel m = model;
  m.effects.push_back(c.fit.effect);
  const auto ll = step_log_likelihoods(m.bind(heldout.log->schema), heldout);
  double d = 0.0;
  for (size_t k = 0; k < ll.size(); ++k) d += ll[k] - base_held[k];
  c.heldout_delta_nll_per_step = heldout.size() ? -d / static_cast<double>(heldout.size()) : 0.0;
  // On held-out data it must gain at least one nat per fitted parameter (an AIC-like bar): a change that only
  // fits the train noise gains about nothing there.
  c.significant = c.fit.num_params > 0 && c.weighed_delta_bic < opt.bic_threshold && d > c.fit.num_params;
  return c;
}

std::vector<Candidate> score_candidates(const motion::MotionModel& model, const StepSet& train,
                                        const StepSet& heldout, const DiagnoseOptions& opt) {
  const auto templates = candidate_effects(model, train, opt);
  const motion::BoundModel b0 = model.bind(train.log->schema);
  const auto base_train = step_log_likelihoods(b0, train);
  const auto base_held = step_log_likelihoods(b0, heldout);

  std::vector<Candidate> out(templates.size());
  std::atomic<size_t> next{0};
  std::vector<std::string> errors(templates.size());
  const auto work = [&] {
    for (size_t i = next++; i < templates.size(); i = next++) {
      try {
        FittedEffect fit = fit_effect(model, templates[i], train, base_train);
        // A template with values is a start the screen found far from zero (a slope under a sharp base
        // component, screen.h), where Newton from zero stops at the nearest bump: the better of the two fits.
        if (std::any_of(templates[i].values.begin(), templates[i].values.end(), [](double v) { return v != 0.0; })) {
          FittedEffect from_start = fit_effect(model, templates[i], train, base_train, true);
          if (from_start.delta_ll > fit.delta_ll) fit = std::move(from_start);
        }
        out[i] = score_fitted(model, std::move(fit), train, heldout, base_train, base_held, opt);
      } catch (const std::exception& e) {
        errors[i] = templates[i].label() + ": " + e.what();
        out[i].delta_bic = 1e300;
      }
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < opt.threads; ++t) pool.emplace_back(work);
  work();
  for (auto& t : pool) t.join();
  for (const auto& e : errors)
    if (!e.empty()) log::warn("calib", "candidate failed: ", e);
  std::erase_if(out, [](const Candidate& c) { return c.delta_bic >= 1e299; });
  std::stable_sort(out.begin(), out.end(), [](const Candidate& a, const Candidate& b) {
    if (a.significant != b.significant) return a.significant;
    return a.delta_bic < b.delta_bic;
  });
  return out;
}

namespace {

bool mean_form(const Effect& e) {
  if (e.kind == EffectKind::Term) return e.form == motion::Form::Offset || e.form == motion::Form::Scale;
  return e.kind != EffectKind::NoiseScale && e.kind != EffectKind::Mixture && e.kind != EffectKind::OdometryDrift;
}

// The candidate to add: the best, except that a change of the mean that explains at least half as much is
// preferred over a change of the spread, a mode or a drift (shifted residual means also widen the residuals and
// make them look correlated; the spread is left for the next round). Far less is no mean explanation.
const Candidate* choose(const std::vector<Candidate>& cands) {
  if (cands.empty() || !cands[0].significant) return nullptr;
  if (mean_form(cands[0].fit.effect)) return &cands[0];
  for (const auto& c : cands)
    if (c.significant && mean_form(c.fit.effect) && c.fit.delta_ll >= 0.5 * cands[0].fit.delta_ll) return &c;
  return &cands[0];
}

std::string describe(const Effect& e) {
  std::string s = e.label();
  const std::string named = e.named_as();
  if (e.kind == EffectKind::Term && !named.empty()) s += " (" + named + ")";
  return s;
}

}  // namespace

Diagnosis diagnose(const motion::MotionModel& model, const MeasurementLog& log, const std::vector<bool>& heldout_episode,
                   const DiagnoseOptions& opt) {
  opt.validate();
  std::vector<bool> train_episode(heldout_episode.size());
  for (size_t i = 0; i < heldout_episode.size(); ++i) train_episode[i] = !heldout_episode[i];
  const StepSet train = make_step_set(log, train_episode);
  const StepSet held = make_step_set(log, heldout_episode);
  require(train.size() >= 20, "diagnose: the train logs hold fewer than 20 steps");
  require(held.size() >= 1, "diagnose: the held-out logs hold no steps");
  Diagnosis d;
  d.train_steps = train.size();
  d.heldout_steps = held.size();
  motion::MotionModel current = model;
  const size_t first = model.effects.size();
  const auto ladder_row = [&](const motion::MotionModel& m, const std::string& added, double dbic) {
    const motion::BoundModel b = m.bind(log.schema);
    LadderRow r;
    r.added = added;
    r.train_nll_per_step = nll_per_step(step_log_likelihoods(b, train));
    r.heldout_nll_per_step = nll_per_step(step_log_likelihoods(b, held));
    r.delta_bic = dbic;
    r.drift50_m = open_loop_errors(b, held, {50})[0].translation_m;
    return r;
  };
  d.ladder.push_back(ladder_row(current, "", 0.0));
  const auto sum_ll = [&](const motion::MotionModel& m) {
    const auto ll = step_log_likelihoods(m.bind(log.schema), train);
    return std::accumulate(ll.begin(), ll.end(), 0.0);
  };
  d.baseline_train_nll_per_step = d.ladder[0].train_nll_per_step;
  d.baseline_heldout_nll_per_step = d.ladder[0].heldout_nll_per_step;
  std::vector<std::string> added;
  std::optional<Candidate> first_pick;  // what round 0 chose: the conclusion's subject
  for (int round = 0; round < std::max(1, opt.max_effects); ++round) {
    auto cands = score_candidates(current, train, held, opt);
    const Candidate* pick = choose(cands);
    const motion::BoundModel bound = current.bind(log.schema);
    const auto base_train = step_log_likelihoods(bound, train);
    const auto base_held = step_log_likelihoods(bound, held);
    // Simplest sufficient first (a constant change before a by-level one that mostly holds it).
    std::optional<Candidate> simpler;
    if (pick) simpler = simpler_first(current, *pick, cands, train, held, base_train, base_held, opt);
    if (simpler) pick = &*simpler;
    // What it depends on must hold on the held-out episodes too.
    std::optional<Candidate> flat;
    std::string dropped;
    if (pick) flat = flat_unless_dependence_holds(current, *pick, train, held, base_train, base_held, opt);
    if (flat) {
      dropped = pick->fit.effect.label();
      log::info("calib", "round ", round, ": ", dropped, " gains no more on the held-out episodes than ",
                flat->fit.effect.label(), " beyond its parameters; the dependence is dropped");
      pick = &*flat;
    }
    // The same change on more actions (a floor slips under turns too).
    std::optional<Candidate> wider;
    if (pick) wider = widen(current, *pick, train, held, base_train, base_held, opt);
    if (wider) pick = &*wider;
    // The channel from the signature: the same change fitted in each channel; a clearly better one replaces it.
    ChannelEvidence ev;
    Candidate switched;
    if (pick && pick->fit.effect.kind == EffectKind::Term) {
      ev = channel_evidence(current, pick->fit.effect, train);
      std::array<double, 3> gains{ev.delta_ll[0], ev.delta_ll[1], ev.delta_ll[2]};
      if (current.effects.size() > first) {
        gains = channel_gains_refitted(current, first, ev, train);
        std::ostringstream os;
        os.precision(5);
        os << " With the effects added before it refitted beside it, the gains are seen " << gains[0] << ", unseen "
           << gains[1] << ", odometry " << gains[2] << ".";
        ev.summary += os.str();
      }
      int best = static_cast<int>(pick->fit.effect.channel);
      for (int c = 0; c < 3; ++c)
        if (!ev.fits[c].effect.values.empty() && gains[static_cast<size_t>(c)] > gains[static_cast<size_t>(best)] + 5.0)
          best = c;
      if (best != static_cast<int>(pick->fit.effect.channel)) {
        switched = score_fitted(current, ev.fits[best], train, held, base_train, base_held, opt);
        if (switched.significant) {
          ev.chosen = std::string(motion::channel_name(switched.fit.effect.channel));
          ev.switched_from = pick->fit.effect.label();
          pick = &switched;
        }
      }
    }
    if (round == 0) {
      d.candidates = cands;
      if (pick) d.evidence = ev.effect.empty() ? channel_evidence(current, pick->fit.effect, train) : ev;
      // A pick the reasoning steps made (not one of the scored candidates) leads the list.
      const bool made = pick == &switched || (simpler && pick == &*simpler) || (flat && pick == &*flat) ||
                        (wider && pick == &*wider);
      if (pick && pick != &cands[0] && !made && mean_form(pick->fit.effect) && !mean_form(cands[0].fit.effect))
        d.preferred_mean_over = cands[0].fit.effect.label();
      if (made) d.candidates.insert(d.candidates.begin(), *pick);
      d.dependence_not_held = dropped;
      if (pick) first_pick = *pick;
    }
    if (!pick || round >= opt.max_effects) break;
    current.effects.push_back(pick->fit.effect);
    added.push_back(describe(pick->fit.effect));
    // Compound causes: refit every added effect given the others, by coordinate ascent until a sweep gains less
    // than one nat (effects that share a direction, a seen scale and an unseen one by floor, trade slowly).
    if (current.effects.size() - first > 1) {
      double last = sum_ll(current);
      for (int sweep = 0; sweep < opt.refit_sweeps; ++sweep) {
        refit_sweep(current, first, train);
        const double now = sum_ll(current);
        if (now - last < 1.0) break;
        last = now;
      }
    }
    d.ladder.push_back(ladder_row(current, pick->fit.effect.label(), pick->delta_bic));
  }
  d.fitted = current;
  std::ostringstream os;
  os.precision(4);
  const Candidate* top = first_pick ? &*first_pick : nullptr;
  if (!top) {
    d.missing_effect_found = false;
    os << "No candidate effect is significant (delta BIC < " << opt.bic_threshold
       << " with a held-out gain): the model explains these logs as well as any single added effect.";
    if (!d.candidates.empty()) {
      const Candidate& c = d.candidates[0];
      os << " Closest: " << c.fit.effect.label() << " (delta BIC " << c.delta_bic;
      if (c.weighed_delta_bic != c.delta_bic) os << "; " << c.weighed_delta_bic << " allowing for the base's own error";
      os << ").";
    }
  } else {
    d.missing_effect_found = true;
    std::set<std::string> seen{claim_key(top->fit.effect)};
    for (const Candidate& c : d.candidates) {
      if (&c == top) continue;
      if (!c.significant || c.delta_bic - top->delta_bic > opt.indistinguishable_bic) continue;
      if (seen.insert(claim_key(c.fit.effect)).second) d.indistinguishable_from.push_back(c.fit.effect.label());
    }
    if (d.indistinguishable_from.empty()) {
      os << "Missing effect: " << describe(top->fit.effect) << " (delta BIC " << top->delta_bic
         << ", held-out NLL per step " << top->heldout_delta_nll_per_step << "). " << top->fit.effect.explanation();
    } else {
      os << "The data show a missing effect but cannot tell apart " << top->fit.effect.label();
      for (const auto& s : d.indistinguishable_from) os << ", " << s;
      os << " (delta BIC within " << opt.indistinguishable_bic
         << "); record data where these covariates or mechanisms vary independently before choosing.";
    }
    if (!d.preferred_mean_over.empty())
      os << " A change of the mean is preferred over " << d.preferred_mean_over << " (a change of the spread).";
    if (!d.dependence_not_held.empty())
      os << " " << d.dependence_not_held
         << " scored better on train, but its dependence gained nothing on the held-out episodes beyond its parameters.";
    if (!d.evidence.summary.empty()) os << " " << d.evidence.summary;
    if (added.size() > 1) {
      os << " Jointly fitted, the ladder adds:";
      for (const auto& a : added) os << " " << a << ";";
    }
  }
  long long base_steps = 0;
  bool all_fitted = true;
  for (const auto& am : model.actions) base_steps += am.fitted_on_steps, all_fitted &= am.fitted_on_steps > 0;
  if (opt.base_uncertainty && all_fitted) {
    d.base_fitted_on_steps = static_cast<size_t>(base_steps);
    os << " The base was fitted on " << base_steps
       << " steps: each candidate's constant part is weighed against the base's own sampling error (--exact-base: not).";
  }
  d.conclusion = os.str();
  return d;
}

nlohmann::json Diagnosis::to_json(size_t max_candidates) const {
  nlohmann::json j;
  j["missing_effect_found"] = missing_effect_found;
  j["conclusion"] = conclusion;
  j["baseline"] = {{"heldout_nll_per_step", baseline_heldout_nll_per_step},
                   {"train_nll_per_step", baseline_train_nll_per_step},
                   {"train_steps", train_steps},
                   {"heldout_steps", heldout_steps}};
  j["indistinguishable_from"] = indistinguishable_from;
  j["base_fitted_on_steps"] = base_fitted_on_steps;
  if (!evidence.effect.empty()) j["channel_evidence"] = evidence.to_json();
  if (!preferred_mean_over.empty()) j["preferred_mean_over"] = preferred_mean_over;
  if (!dependence_not_held.empty()) j["dependence_not_held"] = dependence_not_held;
  j["candidates"] = nlohmann::json::array();
  for (size_t i = 0; i < candidates.size() && i < max_candidates; ++i) j["candidates"].push_back(candidates[i].to_json());
  j["num_candidates"] = candidates.size();
  j["ladder"] = nlohmann::json::array();
  for (const auto& r : ladder)
    j["ladder"].push_back({{"added", r.added.empty() ? nlohmann::json(nullptr) : nlohmann::json(r.added)},
                           {"train_nll_per_step", r.train_nll_per_step},
                           {"heldout_nll_per_step", r.heldout_nll_per_step},
                           {"delta_bic", r.delta_bic},
                           {"heldout_drift_50_steps_m", r.drift50_m}});
  return j;
}

}  // namespace ans::calib
