#pragma once
// The `ans trainer` process without its command line: a DDS participant (UDP only, like the worker's link), the
// sample intake, the learner, the weight broadcast, checkpoints, metrics and the report, until `stop()` says so
// or `seconds` pass. Plain C++ header.
#include <cstdint>
#include <filesystem>
#include <functional>

#include "dds/config.h"
#include "trainer/distributed/collective.h"
#include "trainer/learner.h"
#include "trainer/service/intake.h"

namespace ans::trainer {

struct TrainerRunConfig {
  std::filesystem::path run_dir;
  TrainerConfig learner;
  IntakeConfig intake;
  dds::DdsConfig dds;
  bool resume = false;            // continue from RUN/checkpoint/ (else a run dir with a checkpoint is refused)
  std::filesystem::path init_weights;  // a new run starts from these slam/global/local.pt (fresh optimisers)
  double seconds = 0;             // 0: until stop()
  int broadcast_every = 100;      // updates (of any kind) between broadcasts ...
  double broadcast_every_s = 60;  // ... or seconds, whichever comes first (only after at least one update)
  int checkpoint_every = 1000;    // updates between checkpoints (and at exit)
  bool checkpoint_memory = true;  // the SLAM memory goes into the checkpoint (8 GB when full)
  double metrics_every_s = 10;
  double progress_every_s = 5;
  // Data-parallel (world_size > 1): rank 0 uses run_dir and alone broadcasts weights and writes the exported
  // weights and the report; rank R > 0 keeps its checkpoint and metrics in run_dir/rank-R.
  DistributedConfig distributed;
  void validate() const;
};

struct TrainerRunResult {
  LearnerCounters counters;
  IntakeStats intake;
  double wall_s = 0, network_s = 0;
};

// Throws ans::Error on bad configuration or an unreadable checkpoint; bad samples are logged and skipped. A
// data-parallel rank that loses the group (another rank died or hung) writes its checkpoint, then throws.
TrainerRunResult run_trainer(const TrainerRunConfig& config, const std::function<bool()>& stop);

}  // namespace ans::trainer
