// Motion-model JSON (server/motion/model.h, what `ans calib fit` writes and --motion-model reads).
#include <nlohmann/json.hpp>

#include "server/motion/bound_model.h"
#include "server/motion/model.h"
#include "tests/fuzz/fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const nlohmann::json j = nlohmann::json::parse(data, data + size, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded()) return 0;  // not JSON: the JSON library's business, covered by load() below
  ans::fuzz::accept_errors([&] {
    const auto m = ans::motion::MotionModel::from_json(j, "fuzz.json");
    // What the simulator and calib do with an accepted model: bind to a schema (expressions meet their names
    // here), sample a step and score it.
    ans::motion::CovariateSchema schema;
    schema.numeric = {"payload_kg", "battery"};
    schema.categorical.push_back({"floor", {"carpet", "tile"}});
    const auto b = m.bind(schema, {.noise_multiplier = 1.0, .allow_missing_covariates = true});
    const double num[2] = {1.5, 12.0};
    const std::int32_t code = 1;
    ans::motion::StepContext ctx;
    ctx.numeric = std::span<const double>(num, 2);
    ctx.categorical_codes = std::span<const std::int32_t>(&code, 1);
    ans::Rng rng = ans::make_rng(1);
    ans::motion::EpisodeState st;
    for (auto a : {ans::motion::Action::Forward, ans::motion::Action::TurnLeft, ans::motion::Action::TurnRight}) {
      ctx.action = a;
      const auto u = b.sample_actuation(ctx, st, rng);
      const auto o = b.sample_odometry(ctx, u, st, rng);
      (void)b.log_likelihood(ctx, u, o, st);
      ctx.previous_action = a;
    }
  });
  return 0;
}

extern "C" void ans_fuzz_seeds(void (*emit)(const std::uint8_t*, std::size_t)) {
  using namespace ans::motion;
  MotionModel m = MotionModel::builtin("locobot");
  const std::string plain = m.to_json().dump();
  emit(reinterpret_cast<const std::uint8_t*>(plain.data()), plain.size());
  // Effects of each dependency type, as `ans calib fit` writes them.
  Effect slip;
  slip.kind = EffectKind::Slip;
  slip.dependency = DependencyType::Categorical;
  slip.depends_on = "floor";
  slip.levels = {"carpet", "tile"};
  slip.values.assign(static_cast<std::size_t>(2 * params_per_block(EffectKind::Slip)), 0.05);
  Effect gain;
  gain.kind = EffectKind::Gain;
  gain.dependency = DependencyType::Numeric;
  gain.depends_on = "battery";
  gain.center = 12.0;
  gain.values.assign(static_cast<std::size_t>(params_per_block(EffectKind::Gain)), 0.01);
  Effect drift;
  drift.kind = EffectKind::OdometryDrift;
  drift.target = Target::Odometry;
  drift.values.assign(static_cast<std::size_t>(params_per_block(EffectKind::OdometryDrift)), 0.001);
  m.effects = {slip, gain, drift};
  const std::string with_effects = m.to_json().dump(1);
  emit(reinterpret_cast<const std::uint8_t*>(with_effects.data()), with_effects.size());
  // Grammar terms of every dependence shape, a mode, a user expression and an unseen covariance.
  m.effects.clear();
  for (const char* spec : {
           R"({"effect":"term","channel":"unseen","form":"scale","component":"all","depends_on":"floor","levels":["carpet","tile"]})",
           R"({"effect":"term","channel":"seen","form":"offset","component":"x","depends_on":"battery","covariate_type":"numeric","shape":"hinge","knot":12})",
           R"({"effect":"term","channel":"odometry","form":"noise","component":"theta","depends_on":"payload_kg","covariate_type":"numeric","shape":"step","knot":2})",
           R"({"effect":"term","channel":"unseen","form":"offset","component":"theta","actions":["turn_left","turn_right"],"depends_on":"action_x_previous"})",
           R"({"effect":"term","channel":"unseen","form":"mode","component":"all","depends_on":"floor","levels":["carpet","tile"],"values":[[0.1,3],[0,0]]})",
           R"({"effect":"term","channel":"unseen","form":"offset","component":"theta","expr":"a * payload_kg^2 + b * heading","parameters":["a","b"],"values":[[0.001,0.0001]]})"})
    m.effects.push_back(Effect::from_json(nlohmann::json::parse(spec)));
  m.actions[0].unseen_cov = {2e-6, 0, 0, 0, 2e-6, 0, 0, 0, 7e-6};
  const std::string grammar = m.to_json().dump(1);
  emit(reinterpret_cast<const std::uint8_t*>(grammar.data()), grammar.size());
}
