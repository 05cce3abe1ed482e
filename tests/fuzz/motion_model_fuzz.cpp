// Motion-model JSON (server/motion/model.h, what `ans calib fit` writes and --motion-model reads).
#include <nlohmann/json.hpp>

#include "server/motion/model.h"
#include "tests/fuzz/fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const nlohmann::json j = nlohmann::json::parse(data, data + size, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded()) return 0;  // not JSON: the JSON library's business, covered by load() below
  ans::fuzz::accept_errors([&] { (void)ans::motion::MotionModel::from_json(j, "fuzz.json"); });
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
}
