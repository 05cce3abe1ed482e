#include "calib/signature.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include <nlohmann/json.hpp>

namespace ans::calib {

using motion::Channel;
using motion::DependencyType;
using motion::Effect;
using motion::EffectKind;

nlohmann::json ChannelEvidence::to_json() const {
  nlohmann::json j;
  j["effect"] = effect;
  j["channel"] = chosen.empty() ? nlohmann::json(nullptr) : nlohmann::json(chosen);
  j["train_delta_log_likelihood"] = {{"seen", delta_ll[0]}, {"unseen", delta_ll[1]}, {"odometry", delta_ll[2]}};
  j["component"] = motion::component_name(component);
  j["levels"] = nlohmann::json::array();
  for (const auto& l : levels)
    j["levels"].push_back({{"level", l.level}, {"steps", l.steps}, {"actuation_residual", l.actuation_residual},
                           {"odometry_residual", l.odometry_residual}});
  j["summary"] = summary;
  if (!switched_from.empty()) j["switched_from"] = switched_from;
  return j;
}

ChannelEvidence channel_evidence(const motion::MotionModel& model, const Effect& effect, const StepSet& train) {
  ChannelEvidence ev;
  ev.effect = effect.label();
  // The component to show: the term's own, else the action's main one.
  // The component to show: the term's own, else forward's x when forward is among its actions (the largest motion),
  // else the turns' theta; the residuals are then taken over the actions that component belongs to.
  const bool has_forward = (effect.actions_mask & 1u) != 0;
  ev.component = effect.kind == EffectKind::Term && effect.component >= 0 ? effect.component : has_forward ? 0 : 2;
  const uint8_t shown_actions = effect.component < 0 || effect.kind != EffectKind::Term
                                    ? static_cast<uint8_t>(has_forward ? 1u : effect.actions_mask)
                                    : effect.actions_mask;
  const auto base_ll = step_log_likelihoods(model.bind(train.log->schema), train);
  if (effect.kind == EffectKind::Term) {
    for (Channel ch : {Channel::Seen, Channel::Unseen, Channel::Odometry}) {
      if (effect.form == motion::Form::Mode && ch != Channel::Unseen) continue;  // a mode is unseen by definition
      Effect e = effect;
      e.channel = ch;
      e.target = ch == Channel::Odometry ? motion::Target::Odometry : motion::Target::Actuation;
      if (ch == effect.channel) {
        motion::MotionModel m = model;
        m.effects.push_back(effect);
        const auto ll = step_log_likelihoods(m.bind(train.log->schema), train);
        double d = 0;
        for (size_t i = 0; i < ll.size(); ++i) d += ll[i] - base_ll[i];
        ev.delta_ll[static_cast<int>(ch)] = d;
        ev.fits[static_cast<int>(ch)].effect = effect;
        ev.fits[static_cast<int>(ch)].delta_ll = d;
      } else {
        ev.fits[static_cast<int>(ch)] = fit_effect(model, e, train, base_ll);
        ev.delta_ll[static_cast<int>(ch)] = ev.fits[static_cast<int>(ch)].delta_ll;
      }
    }
    ev.chosen = std::string(motion::channel_name(effect.channel));
  }
  // Residual means per level (quartile bins for a numeric covariate, heading quadrants).
  motion::MotionModel m = model;
  Effect probe = effect;
  std::fill(probe.values.begin(), probe.values.end(), 0.0);
  m.effects.push_back(probe);
  const motion::BoundModel b0 = model.bind(train.log->schema);
  const motion::BoundModel bp = m.bind(train.log->schema);
  const size_t idx = m.effects.size() - 1;
  std::vector<double> xs;
  const int ni = train.log->schema.numeric_index(effect.depends_on);
  const auto covariate = [&](size_t i) {
    if (effect.dependency == DependencyType::Time) return train.contexts[i].time_s;
    if (effect.dependency == DependencyType::Heading) return train.contexts[i].heading_rad;
    return ni >= 0 ? train.contexts[i].numeric[static_cast<size_t>(ni)] : 0.0;
  };
  const bool binned = effect.dependency == DependencyType::Numeric || effect.dependency == DependencyType::Time;
  // A step or hinge splits at its knot; otherwise quartiles.
  const bool at_knot = binned && effect.kind == EffectKind::Term && effect.shape != motion::Shape::Linear;
  std::vector<double> edges;
  if (at_knot) {
    edges = {effect.knot};
  } else if (binned) {
    for (size_t i = 0; i < train.size(); ++i)
      if (bp.effect_block(idx, train.contexts[i]) >= 0 && std::isfinite(covariate(i))) xs.push_back(covariate(i));
    std::sort(xs.begin(), xs.end());
    for (int q = 1; q < 4 && !xs.empty(); ++q) edges.push_back(xs[xs.size() * static_cast<size_t>(q) / 4]);
  }
  const size_t nlev = at_knot ? 2 : binned ? 4 : effect.dependency == DependencyType::Heading ? 4 : static_cast<size_t>(std::max(1, effect.blocks()));
  std::vector<ChannelEvidence::Level> lv(nlev);
  for (size_t l = 0; l < nlev; ++l) {
    if (binned) {
      std::ostringstream os;
      os.precision(4);
      os << (l == 0 ? "below " : "") << (l == 0 ? edges.empty() ? 0.0 : edges[0] : edges[std::min(l - 1, edges.size() - 1)]);
      if (l > 0 && l + 1 < nlev) os << " to " << edges[std::min(l, edges.size() - 1)];
      if (l + 1 == nlev && l > 0) os << " and above";
      lv[l].level = (binned && effect.dependency == DependencyType::Time ? "time " : effect.depends_on + " ") + os.str();
    } else if (effect.dependency == DependencyType::Heading) {
      const char* q[] = {"heading east (-45..45 deg)", "heading north", "heading west", "heading south"};
      lv[l].level = q[l];
    } else {
      lv[l].level = effect.levels.empty() ? (effect.dependency == DependencyType::Collided ? "collided" : "all steps")
                                          : effect.levels[l];
    }
  }
  const int c = ev.component;
  for (size_t i = 0; i < train.size(); ++i) {
    const int blk = bp.effect_block(idx, train.contexts[i]);
    if (blk < 0 || !((shown_actions >> motion::index_of(train.steps[i].action)) & 1u)) continue;
    size_t l = static_cast<size_t>(blk);
    if (binned) {
      const double x = covariate(i);
      if (!std::isfinite(x)) continue;
      l = static_cast<size_t>(std::upper_bound(edges.begin(), edges.end(), x) - edges.begin());
    } else if (effect.dependency == DependencyType::Heading) {
      const double h = std::remainder(train.contexts[i].heading_rad, 2 * kPi);
      l = static_cast<size_t>(std::fmod(std::floor((h + kPi / 4) / (kPi / 2)) + 4, 4.0));
    }
    if (l >= nlev) continue;
    const auto mo = b0.moments(train.contexts[i], train.steps[i].u);
    const auto u = motion::to_vec(train.steps[i].u), o = motion::to_vec(train.steps[i].o);
    double err = o[static_cast<size_t>(c)] - u[static_cast<size_t>(c)];
    if (c == 2) err = wrap_angle(err);
    lv[l].actuation_residual += u[static_cast<size_t>(c)] - mo.actuation_mean[static_cast<size_t>(c)];
    lv[l].odometry_residual += err - mo.odometry_error_mean[static_cast<size_t>(c)];
    ++lv[l].steps;
  }
  for (auto& l : lv)
    if (l.steps > 0) {
      l.actuation_residual /= l.steps;
      l.odometry_residual /= l.steps;
    }
  ev.levels = lv;
  // The level with the largest actuation or odometry residual tells the story in one sentence.
  std::ostringstream os;
  os.precision(3);
  const double unit = c == 2 ? 180.0 / kPi : 1000.0;
  const char* u = c == 2 ? " deg" : " mm";
  if (!ev.chosen.empty())
    os << "Channel " << ev.chosen << ": the same change fitted in each channel gains log-likelihood seen "
       << ev.delta_ll[0] << ", unseen " << ev.delta_ll[1] << ", odometry " << ev.delta_ll[2] << ".";
  const auto big = std::max_element(lv.begin(), lv.end(), [](const auto& a, const auto& b) {
    return std::max(std::abs(a.actuation_residual), std::abs(a.odometry_residual)) <
           std::max(std::abs(b.actuation_residual), std::abs(b.odometry_residual));
  });
  if (big != lv.end() && big->steps > 0) {
    os << " Mean " << motion::component_name(c) << " residual at " << big->level << ": actuation "
       << big->actuation_residual * unit << u << ", odometry error " << big->odometry_residual * unit << u;
    const double a = big->actuation_residual, r = big->odometry_residual;
    if (a * r < 0 && std::abs(a + r) < 0.5 * std::max(std::abs(a), std::abs(r)))
      os << " (opposite signs: the encoders did not see the change).";
    else if (std::abs(r) < 0.3 * std::abs(a))
      os << " (actuation only: the encoders saw the change).";
    else if (std::abs(a) < 0.3 * std::abs(r))
      os << " (odometry only: a measurement error).";
    else
      os << ".";
  }
  ev.summary = os.str();
  return ev;
}

}  // namespace ans::calib
