#include "agent/learned/weights_slot.h"

#include <torch/torch.h>

#include <filesystem>

#include "common/error.h"
#include "common/log.h"

namespace ans::learned {

namespace {
constexpr const char* kNames[3] = {"slam", "global", "local"};
}

Weights::Weights(const networks::Arch& arch, const torch::Device& device, std::uint64_t seed)
    : arch_(arch), device_(device) {
  torch::manual_seed(seed);
  slam = networks::NeuralSlam(arch_);
  global = networks::GlobalPolicyNet(arch_);
  local = networks::LocalPolicyNet(arch_);
  // Acting always runs the networks in eval mode (no dropout, BatchNorm running statistics).
  slam->to(device_), slam->eval();
  global->to(device_), global->eval();
  local->to(device_), local->eval();
}

int Weights::index_of(const std::string& model) const {
  for (int i = 0; i < 3; ++i)
    if (model == kNames[i]) return i;
  return -1;
}

bool Weights::apply(const std::string& model, std::uint64_t version, const std::string& bytes) {
  const int i = index_of(model);
  const std::string what = "weights '" + model + "' v" + std::to_string(version);
  if (i < 0) {
    log::error("ans", what, ": unknown model (expected slam, global or local); ignored");
    return false;
  }
  try {
    torch::NoGradGuard no_grad;
    if (i == 0) {
      networks::NeuralSlam m(arch_);
      networks::weights_from_bytes(*m, bytes, what);
      m->to(device_), m->eval();
      std::lock_guard<std::mutex> lock(mutex_);
      pending_slam_ = m;
    } else if (i == 1) {
      networks::GlobalPolicyNet m(arch_);
      networks::weights_from_bytes(*m, bytes, what);
      m->to(device_), m->eval();
      std::lock_guard<std::mutex> lock(mutex_);
      pending_global_ = m;
    } else {
      networks::LocalPolicyNet m(arch_);
      networks::weights_from_bytes(*m, bytes, what);
      m->to(device_), m->eval();
      std::lock_guard<std::mutex> lock(mutex_);
      pending_local_ = m;
    }
    std::lock_guard<std::mutex> lock(mutex_);
    pending_versions_[i] = version;
    has_pending_ = true;
    return true;
  } catch (const std::exception& e) {
    log::error("ans", what, ": rejected, keeping the current weights: ", e.what());
    return false;
  }
}

void Weights::swap_pending() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!has_pending_) return;
  if (pending_slam_) slam = pending_slam_, versions_[0] = pending_versions_[0], pending_slam_ = nullptr;
  if (pending_global_) global = pending_global_, versions_[1] = pending_versions_[1], pending_global_ = nullptr;
  if (pending_local_) local = pending_local_, versions_[2] = pending_versions_[2], pending_local_ = nullptr;
  has_pending_ = false;
  log::debug("ans", "weights in use: slam v", versions_[0], ", global v", versions_[1], ", local v", versions_[2]);
}

void Weights::load_dir(const std::string& dir) {
  namespace fs = std::filesystem;
  require(fs::is_directory(dir), "weights: '" + dir + "' is not a directory");
  torch::nn::Module* modules[3] = {slam.ptr().get(), global.ptr().get(), local.ptr().get()};
  for (int i = 0; i < 3; ++i) {
    const fs::path p = fs::path(dir) / (std::string(kNames[i]) + ".pt");
    if (!fs::exists(p)) {
      log::info("ans", p.string(), " not found: ", kNames[i], " keeps its initial random weights");
      continue;
    }
    networks::load_weights(*modules[i], p.string());
    modules[i]->to(device_);
    modules[i]->eval();
    log::info("ans", "loaded ", p.string());
  }
}

void Weights::save_dir(const std::string& dir) const {
  std::filesystem::create_directories(dir);
  networks::save_weights(*slam, dir + "/slam.pt");
  networks::save_weights(*global, dir + "/global.pt");
  networks::save_weights(*local, dir + "/local.pt");
}

std::string Weights::bytes(const std::string& model) const {
  switch (index_of(model)) {
    case 0: return networks::weights_to_bytes(*slam);
    case 1: return networks::weights_to_bytes(*global);
    case 2: return networks::weights_to_bytes(*local);
  }
  throw Error("weights: unknown model '" + model + "' (expected slam, global or local)");
}

std::uint64_t Weights::version(const std::string& model) const {
  const int i = index_of(model);
  require(i >= 0, "weights: unknown model '" + model + "' (expected slam, global or local)");
  return versions_[i];
}

}  // namespace ans::learned
