#pragma once
// Mixed precision for the network math: the convolution / matrix-heavy parts of each network (ResNet trunks, conv
// stacks, the big linear layers) run under LibTorch autocast in bfloat16 where the hardware has native bf16 matrix
// units (AMX-BF16 on recent Xeons: ~2.5x faster SLAM updates than fp32 here), while weights, optimiser state,
// losses, sigmoids, the spatial warp, the GRU and the output heads stay float32 (each network's outputs are
// float32 whatever the precision). Process-wide like the thread count: init_runtime sets it once at start-up.
// No LibTorch include here: this header is cheap.
#include <string>

namespace ans::networks {

enum class Precision { fp32, bf16 };

// "fp32" | "bf16" | "auto"; auto = bf16 on a CPU with AMX-BF16 when no CUDA device is used, else fp32.
// Throws ans::Error naming the value otherwise.
Precision resolve_precision(const std::string& name, bool cuda);
const char* precision_name(Precision p);
// The CPU has AMX-BF16 tiles the kernel lets processes use (/proc/cpuinfo flag amx_bf16).
bool cpu_has_amx_bf16();

void set_precision(Precision p);
Precision precision();  // fp32 until set_precision / init_runtime

// Sets the process precision for its lifetime and restores the previous one (tests, an fp32 evaluation).
class PrecisionOverride {
 public:
  explicit PrecisionOverride(Precision p) : previous_(precision()) { set_precision(p); }
  ~PrecisionOverride() { set_precision(previous_); }
  PrecisionOverride(const PrecisionOverride&) = delete;
  PrecisionOverride& operator=(const PrecisionOverride&) = delete;

 private:
  Precision previous_;
};

// While alive, the calling thread's network math runs in bf16 autocast if the process precision is bf16 (CPU or
// CUDA autocast after `cuda`); a no-op in fp32. Nests; restores the previous autocast state on exit.
class MixedPrecisionScope {
 public:
  explicit MixedPrecisionScope(bool cuda);
  ~MixedPrecisionScope();
  MixedPrecisionScope(const MixedPrecisionScope&) = delete;
  MixedPrecisionScope& operator=(const MixedPrecisionScope&) = delete;

 private:
  bool active_ = false, cuda_ = false, was_enabled_ = false;
};

}  // namespace ans::networks
