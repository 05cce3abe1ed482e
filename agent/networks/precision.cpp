#include "agent/networks/precision.h"

#include <ATen/autocast_mode.h>

#include <atomic>
#include <fstream>
#include <sstream>

#include "common/error.h"

namespace ans::networks {
namespace {
std::atomic<Precision> g_precision{Precision::fp32};
}  // namespace

bool cpu_has_amx_bf16() {
  static const bool has = [] {
    std::ifstream in("/proc/cpuinfo");
    std::string line;
    while (std::getline(in, line)) {
      if (line.rfind("flags", 0) != 0) continue;
      std::istringstream words(line);
      for (std::string w; words >> w;)
        if (w == "amx_bf16") return true;
      return false;
    }
    return false;
  }();
  return has;
}

Precision resolve_precision(const std::string& name, bool cuda) {
  if (name == "fp32") return Precision::fp32;
  if (name == "bf16") return Precision::bf16;
  require(name == "auto", "precision '" + name + "': expected fp32, bf16 or auto");
  return !cuda && cpu_has_amx_bf16() ? Precision::bf16 : Precision::fp32;
}

const char* precision_name(Precision p) { return p == Precision::bf16 ? "bf16" : "fp32"; }

void set_precision(Precision p) { g_precision.store(p, std::memory_order_relaxed); }
Precision precision() { return g_precision.load(std::memory_order_relaxed); }

MixedPrecisionScope::MixedPrecisionScope(bool cuda) : cuda_(cuda) {
  if (precision() != Precision::bf16) return;
  active_ = true;
  if (cuda_) {
    was_enabled_ = at::autocast::is_enabled();
    at::autocast::set_autocast_gpu_dtype(at::kBFloat16);
    at::autocast::set_enabled(true);
  } else {
    was_enabled_ = at::autocast::is_cpu_enabled();
    at::autocast::set_autocast_cpu_dtype(at::kBFloat16);
    at::autocast::set_cpu_enabled(true);
  }
  at::autocast::increment_nesting();
}

MixedPrecisionScope::~MixedPrecisionScope() {
  if (!active_) return;
  // The bf16 copies of the weights are cached while autocast is on; drop them when the outermost scope ends, so the
  // next pass sees the optimiser's updated float32 weights.
  if (at::autocast::decrement_nesting() == 0) at::autocast::clear_cache();
  if (cuda_)
    at::autocast::set_enabled(was_enabled_);
  else
    at::autocast::set_cpu_enabled(was_enabled_);
}

}  // namespace ans::networks
