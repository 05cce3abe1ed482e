#include "server/service/env_pool.h"

#include <algorithm>

#include "common/error.h"

namespace ans::service {

void EnvPoolConfig::validate() const {
  require(num_envs >= 1 && num_envs <= 4096, "env pool: --envs " + std::to_string(num_envs) + " is outside 1..4096");
  require(!scenes.empty(), "env pool: the scene pool is empty");
  for (const std::string& s : scenes) require(!s.empty(), "env pool: a scene name is empty");
}

EnvPool::EnvPool(EnvPoolConfig config) : config_(std::move(config)) {
  config_.validate();
  slots_.resize(config_.num_envs);
  for (std::size_t i = 0; i < slots_.size(); ++i) {
    slots_[i].id = static_cast<EnvId>(i);
    slots_[i].scene = config_.scenes[i % config_.scenes.size()];
  }
}

std::vector<EnvId> EnvPool::assign(const WorkerId& worker, std::size_t count) {
  require(!worker.empty(), "env pool: empty worker id");
  std::vector<EnvId> out;
  for (EnvSlot& s : slots_) {
    if (out.size() == count) break;
    if (!s.owner.empty()) continue;
    s.owner = worker;
    out.push_back(s.id);
  }
  num_assigned_ += out.size();
  return out;
}

std::vector<EnvId> EnvPool::release_all(const WorkerId& worker) {
  std::vector<EnvId> out;
  for (EnvSlot& s : slots_) {
    if (!worker.empty() && s.owner == worker) {
      s.owner.clear();
      out.push_back(s.id);
    }
  }
  num_assigned_ -= out.size();
  return out;
}

bool EnvPool::release(const WorkerId& worker, EnvId env) {
  if (worker.empty() || !owns(worker, env)) return false;
  slots_[env].owner.clear();
  --num_assigned_;
  return true;
}

std::vector<EnvId> EnvPool::owned_by(const WorkerId& worker) const {
  std::vector<EnvId> out;
  for (const EnvSlot& s : slots_) {
    if (!worker.empty() && s.owner == worker) out.push_back(s.id);
  }
  return out;
}

const EnvSlot& EnvPool::slot(EnvId env) const {
  require(contains(env), "env pool: unknown environment id " + std::to_string(env));
  return slots_[env];
}

void EnvPool::start_episode(EnvId env, const std::string& scene, std::uint64_t episode_id) {
  require(contains(env), "env pool: unknown environment id " + std::to_string(env));
  if (!scene.empty()) {
    require(std::find(config_.scenes.begin(), config_.scenes.end(), scene) != config_.scenes.end(),
            "env pool: scene '" + scene + "' is not in the scene pool");
    slots_[env].scene = scene;
  }
  slots_[env].episode_id = episode_id;
}

}  // namespace ans::service
