#include "calib/diagnose.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <numeric>
#include <set>
#include <sstream>
#include <thread>

#include <nlohmann/json.hpp>

#include "calib/metrics.h"
#include "common/error.h"
#include "common/log.h"

namespace ans::calib {

using motion::DependencyType;
using motion::Effect;
using motion::EffectKind;
using motion::Target;

void DiagnoseOptions::validate() const {
  require(max_effects >= 0 && max_effects <= 10, "diagnose: max effects must be in [0, 10]");
  require(threads >= 1 && threads <= 64, "diagnose: threads must be in [1, 64]");
  require(indistinguishable_bic >= 0, "diagnose: indistinguishable BIC margin must be >= 0");
}

namespace {

std::string dependency_key(const Effect& e) {
  const auto j = e.to_json();
  return j["depends_on"].is_null() ? std::string("none") : j["depends_on"].get<std::string>();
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
  j["delta_bic"] = delta_bic;
  j["train_delta_log_likelihood"] = fit.delta_ll;
  j["num_params"] = fit.num_params;
  j["heldout_delta_nll_per_step"] = heldout_delta_nll_per_step;
  j["significant"] = significant;
  j["explanation"] = spec["explanation"];
  j["spec"] = spec;
  return j;
}

std::vector<Effect> candidate_effects(const StepSet& train) {
  const MeasurementLog& log = *train.log;
  std::vector<Effect> out;
  const uint8_t groups[] = {1, 2, 4, 6, 7};
  const auto make = [](EffectKind k, Target t, uint8_t mask, DependencyType d, const std::string& dep) {
    Effect e;
    e.kind = k;
    e.target = t;
    e.actions_mask = mask;
    e.dependency = d;
    e.depends_on = dep;
    return e;
  };
  // Covariates: user columns (levels seen in train), time, previous action.
  struct Cov {
    DependencyType type;
    std::string name;
    std::vector<std::string> levels;
  };
  std::vector<Cov> covs;
  for (const auto& n : log.schema.numeric) covs.push_back({DependencyType::Numeric, n, {}});
  for (size_t c = 0; c < log.schema.categorical.size(); ++c) {
    std::set<int32_t> used;
    for (const auto& ctx : train.contexts) used.insert(ctx.categorical_codes[c]);
    std::vector<std::string> levels;
    for (int32_t code : used)
      if (code >= 0) levels.push_back(log.schema.categorical[c].levels[static_cast<size_t>(code)]);
    std::sort(levels.begin(), levels.end());
    if (levels.size() >= 2 || !levels.empty()) covs.push_back({DependencyType::Categorical, log.schema.categorical[c].name, levels});
  }
  if (log.has_t) covs.push_back({DependencyType::Time, "", {}});
  for (uint8_t g : groups) {
    for (const Cov& c : covs) {
      for (EffectKind k : {EffectKind::Slip, EffectKind::Gain, EffectKind::NoiseScale}) {
        Effect e = make(k, Target::Actuation, g, c.type, c.name);
        e.levels = c.levels;
        out.push_back(e);
      }
      Effect e = make(EffectKind::NoiseScale, Target::Odometry, g, c.type, c.name);
      e.levels = c.levels;
      out.push_back(e);
    }
    const std::vector<std::string> prev = {"start", "forward", "turn_left", "turn_right"};
    for (auto [k, t] : {std::pair{EffectKind::Backlash, Target::Actuation}, std::pair{EffectKind::NoiseScale, Target::Actuation},
                        std::pair{EffectKind::NoiseScale, Target::Odometry}}) {
      Effect e = make(k, t, g, DependencyType::PreviousAction, "");
      e.levels = prev;
      out.push_back(e);
    }
    out.push_back(make(EffectKind::Slope, Target::Actuation, g, DependencyType::Heading, ""));
    if (log.has_collided) out.push_back(make(EffectKind::CollisionSlide, Target::Actuation, g, DependencyType::Collided, ""));
    out.push_back(make(EffectKind::Slip, Target::Actuation, g, DependencyType::None, ""));
    for (Target t : {Target::Actuation, Target::Odometry}) {
      out.push_back(make(EffectKind::Scale, t, g, DependencyType::None, ""));
      out.push_back(make(EffectKind::NoiseScale, t, g, DependencyType::None, ""));
      if (g == 1 || g == 2 || g == 4) {
        out.push_back(make(EffectKind::Bias, t, g, DependencyType::None, ""));
        out.push_back(make(EffectKind::Mixture, t, g, DependencyType::None, ""));
      }
    }
  }
  out.push_back(make(EffectKind::OdometryDrift, Target::Odometry, 7, DependencyType::None, ""));
  for (auto& e : out) e.values.assign(static_cast<size_t>(e.blocks() * motion::params_per_block(e.kind)), 0.0);
  return out;
}

std::vector<Candidate> score_candidates(const motion::MotionModel& model, const StepSet& train,
                                        const StepSet& heldout, const DiagnoseOptions& opt) {
  const auto templates = candidate_effects(train);
  const motion::BoundModel b0 = model.bind(train.log->schema);
  const auto base_train = step_log_likelihoods(b0, train);
  const auto base_held = step_log_likelihoods(b0, heldout);
  const double n = static_cast<double>(std::max<size_t>(train.size(), 2));
  std::vector<Candidate> out(templates.size());
  std::atomic<size_t> next{0};
  std::vector<std::string> errors(templates.size());
  const auto work = [&] {
    for (size_t i = next++; i < templates.size(); i = next++) {
      try {
        Candidate c;
        c.fit = fit_effect(model, templates[i], train, base_train);
        c.delta_bic = c.fit.num_params * std::log(n) - 2.0 * c.fit.delta_ll;
        motion::MotionModel m = model;
        m.effects.push_back(c.fit.effect);
        const motion::BoundModel b = m.bind(heldout.log->schema);
        const auto ll = step_log_likelihoods(b, heldout);
        double d = 0.0;
        for (size_t k = 0; k < ll.size(); ++k) d += ll[k] - base_held[k];
        c.heldout_delta_nll_per_step = heldout.size() ? -d / static_cast<double>(heldout.size()) : 0.0;
        c.significant = c.fit.num_params > 0 && c.delta_bic < opt.bic_threshold && c.heldout_delta_nll_per_step < 0.0;
        out[i] = std::move(c);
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
  d.baseline_train_nll_per_step = d.ladder[0].train_nll_per_step;
  d.baseline_heldout_nll_per_step = d.ladder[0].heldout_nll_per_step;
  for (int round = 0; round < std::max(1, opt.max_effects); ++round) {
    auto cands = score_candidates(current, train, held, opt);
    if (round == 0) d.candidates = cands;
    if (cands.empty() || !cands[0].significant || round >= opt.max_effects) break;
    current.effects.push_back(cands[0].fit.effect);
    d.ladder.push_back(ladder_row(current, cands[0].fit.effect.label(), cands[0].delta_bic));
  }
  d.fitted = current;
  std::ostringstream os;
  os.precision(4);
  if (d.candidates.empty() || !d.candidates[0].significant) {
    d.missing_effect_found = false;
    os << "No candidate effect is significant (delta BIC < " << opt.bic_threshold
       << " with a held-out gain): the model explains these logs as well as any single added effect.";
    if (!d.candidates.empty())
      os << " Closest: " << d.candidates[0].fit.effect.label() << " (delta BIC " << d.candidates[0].delta_bic << ").";
  } else {
    d.missing_effect_found = true;
    const Candidate& top = d.candidates[0];
    std::set<std::string> seen{std::string(motion::effect_name(top.fit.effect.kind)) + "|" + dependency_key(top.fit.effect)};
    for (size_t i = 1; i < d.candidates.size(); ++i) {
      const Candidate& c = d.candidates[i];
      if (!c.significant || c.delta_bic - top.delta_bic > opt.indistinguishable_bic) break;
      const std::string key = std::string(motion::effect_name(c.fit.effect.kind)) + "|" + dependency_key(c.fit.effect);
      if (seen.insert(key).second) d.indistinguishable_from.push_back(c.fit.effect.label());
    }
    if (d.indistinguishable_from.empty()) {
      os << "Missing effect: " << top.fit.effect.label() << " (delta BIC " << top.delta_bic
         << ", held-out NLL per step " << top.heldout_delta_nll_per_step << "). " << motion::explanation(top.fit.effect.kind);
    } else {
      os << "The data show a missing effect but cannot tell apart " << top.fit.effect.label();
      for (const auto& s : d.indistinguishable_from) os << ", " << s;
      os << " (delta BIC within " << opt.indistinguishable_bic
         << "); record data where these covariates or mechanisms vary independently before choosing.";
    }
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
