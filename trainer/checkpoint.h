#pragma once
// Checkpoints: networks, optimisers, named counters, the caller's ans::Rng and LibTorch's CPU generator, in one
// file written atomically (temporary + rename). Loading restores everything in place, so training resumes with the
// same numbers it would have produced without stopping. A LibTorch header.
#include <torch/nn/module.h>
#include <torch/optim/optimizer.h>
#include <torch/serialize/archive.h>

#include <map>
#include <string>
#include <vector>

#include "common/rng.h"

namespace ans::trainer {

struct CheckpointParts {
  std::vector<std::pair<std::string, torch::nn::Module*>> modules;
  std::vector<std::pair<std::string, torch::optim::Optimizer*>> optimizers;
  std::map<std::string, int64_t> counters;  // e.g. "slam_updates", "env_steps"
  Rng* rng = nullptr;                       // optional
};

// The modules and optimisers of `parts` into / from an archive (also rank 0's state for data-parallel ranks,
// Learner::shared_state). load_parts throws ans::Error naming `what` and the missing part.
void save_parts(torch::serialize::OutputArchive& root, const CheckpointParts& parts);
void load_parts(torch::serialize::InputArchive& root, CheckpointParts& parts, const std::string& what);

void save_checkpoint(const std::string& path, const CheckpointParts& parts);
// Fills the modules and optimisers named in `parts` (every name must be in the file), replaces `counters` with the
// file's, restores the generators. Throws ans::Error naming the file on a missing file or part.
void load_checkpoint(const std::string& path, CheckpointParts& parts);

}  // namespace ans::trainer
