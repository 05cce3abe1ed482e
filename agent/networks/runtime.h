#pragma once
// Process-wide set-up for network math, called once at start-up by anything that trains or runs networks (the
// trainer, agent workers, benchmarks): LibTorch's intra-op threads (1 by default in LibTorch 1.13) and glibc
// malloc thresholds (without them every large tensor is a fresh mmap and training runs ~2.5x slower in page faults),
// and the precision of the network math (precision.h).
#include <string>

#include "agent/networks/precision.h"

namespace ans::networks {

struct RuntimeConfig {
  int threads = 0;          // intra-op threads; 0 = all hardware threads
  bool tune_malloc = true;  // M_MMAP_THRESHOLD 512 MiB, M_TRIM_THRESHOLD 1 GiB
  std::string precision = "auto";  // fp32 | bf16 | auto (resolve_precision)
  void validate() const;
};

struct RuntimeInfo {
  int threads = 0;
  bool cuda = false;  // a CUDA device is visible to LibTorch
  Precision precision = Precision::fp32;
};

RuntimeInfo init_runtime(const RuntimeConfig& config = {});

}  // namespace ans::networks
