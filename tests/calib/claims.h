#pragma once
// What a diagnosis claims (channel, covariate, form of an effect) and whether it names a known cause: shared by the
// mechanism-level tests and the real-log tests.
#include <cstdlib>
#include <string>

#include <nlohmann/json.hpp>

#include "server/motion/effect.h"
#include "tests/calib/mechanism.h"

namespace ans::calib {

inline int env_int(const char* name, int fallback) {
  const char* v = std::getenv(name);
  return v && *v ? std::atoi(v) : fallback;
}

struct Claim {
  std::string channel, covariate, form;  // form: mean, noise, mode, drift
  std::string text() const { return channel + " " + form + " / " + covariate; }
};

inline Claim claim_of(const motion::Effect& e) {
  using motion::EffectKind;
  const auto j = e.to_json();
  const std::string dep = j["depends_on"].is_null() ? "none" : j["depends_on"].get<std::string>();
  switch (e.kind) {
    case EffectKind::Term:
      return {std::string(motion::channel_name(e.channel)), dep,
              e.form == motion::Form::Noise ? "noise" : e.form == motion::Form::Mode ? "mode" : "mean"};
    case EffectKind::Slope: return {"unseen", "heading", "mean"};
    case EffectKind::CollisionSlide: return {"unseen", "collided", "mean"};
    case EffectKind::Mixture: return {e.target == motion::Target::Odometry ? "odometry" : "seen", "none", "mode"};
    case EffectKind::OdometryDrift: return {"odometry", "none", "drift"};
    default: return {"?", dep, std::string(motion::effect_name(e.kind))};
  }
}

inline bool same_covariate(const std::string& a, const std::string& b) {
  const auto prev = [](const std::string& s) { return s == "previous_action" || s == "action_x_previous"; };
  return a == b || (prev(a) && prev(b));
}

inline bool matches(const Claim& c, const mech::Truth& t) {
  const std::string form = t.form == "offset" || t.form == "scale" ? "mean" : t.form;
  return c.channel == t.channel && same_covariate(c.covariate, t.covariate) && c.form == form;
}

}  // namespace ans::calib
