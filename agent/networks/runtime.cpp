#include "agent/networks/runtime.h"

#include <ATen/Context.h>
#include <ATen/Parallel.h>
#include <malloc.h>
#include <torch/cuda.h>

#include <thread>

#include "common/error.h"
#include "common/log.h"

namespace ans::networks {

void RuntimeConfig::validate() const {
  require(threads >= 0, "runtime: threads must be >= 0");
  resolve_precision(precision, false);  // throws on an unknown name
}

RuntimeInfo init_runtime(const RuntimeConfig& config) {
  config.validate();
  if (config.tune_malloc) {
    mallopt(M_MMAP_THRESHOLD, 512 << 20);
    mallopt(M_TRIM_THRESHOLD, 1 << 30);
  }
  RuntimeInfo info;
  info.threads = config.threads > 0 ? config.threads : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  at::set_num_threads(info.threads);
  // Denormal floats (e.g. a GRU state decaying toward 0) can make CPU math much slower: flush them to zero.
  at::globalContext().setFlushDenormal(true);
  info.cuda = torch::cuda::is_available();
  info.precision = resolve_precision(config.precision, info.cuda);
  set_precision(info.precision);
  log::info("runtime", "torch threads ", info.threads, ", device ", info.cuda ? "cuda" : "cpu", ", precision ",
            precision_name(info.precision), config.tune_malloc ? ", malloc tuned" : "");
  return info;
}

}  // namespace ans::networks
