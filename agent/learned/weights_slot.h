#pragma once
// The learned agent's three networks and their replacement by new weights (internal; a LibTorch header, included
// only by agent/learned/*.cpp). New blobs are deserialised on the caller's thread into fresh modules ("pending")
// and swapped in by the step thread at the start of a round, so a broadcast never stalls or splits a step.
#include <torch/nn.h>

#include <cstdint>
#include <mutex>
#include <string>

#include "agent/networks/modules.h"

namespace ans::learned {

class Weights {
 public:
  Weights(const networks::Arch& arch, const torch::Device& device, std::uint64_t seed);

  // Thread-safe. Logs and returns false on an unknown model or a blob that does not fit.
  bool apply(const std::string& model, std::uint64_t version, const std::string& bytes);
  // Step thread: installs what apply() prepared since the last call.
  void swap_pending();
  void load_dir(const std::string& dir);
  void save_dir(const std::string& dir) const;
  std::string bytes(const std::string& model) const;
  std::uint64_t version(const std::string& model) const;
  std::uint64_t max_version() const { return std::max({versions_[0], versions_[1], versions_[2]}); }

  networks::NeuralSlam slam{nullptr};
  networks::GlobalPolicyNet global{nullptr};
  networks::LocalPolicyNet local{nullptr};

 private:
  int index_of(const std::string& model) const;  // -1 when unknown
  networks::Arch arch_;
  torch::Device device_;
  std::uint64_t versions_[3] = {0, 0, 0};
  std::mutex mutex_;
  bool has_pending_ = false;
  networks::NeuralSlam pending_slam_{nullptr};
  networks::GlobalPolicyNet pending_global_{nullptr};
  networks::LocalPolicyNet pending_local_{nullptr};
  std::uint64_t pending_versions_[3] = {0, 0, 0};
};

}  // namespace ans::learned
