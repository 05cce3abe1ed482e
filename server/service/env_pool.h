#pragma once
// K environment slots over a scene pool; each slot is free or assigned to one worker. Plain C++, no DDS.
// Not thread-safe: the DDS service drives it from its one service thread.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace ans::service {

using EnvId = std::uint32_t;
using WorkerId = std::string;  // a worker's participant GUID prefix (24 hex digits)

struct EnvPoolConfig {
  std::size_t num_envs = 4;
  std::vector<std::string> scenes;  // env i starts on scenes[i % size]
  void validate() const;            // throws ans::Error
};

struct EnvSlot {
  EnvId id = 0;
  std::string scene;
  std::uint64_t episode_id = 0;
  WorkerId owner;  // empty = free
};

class EnvPool {
 public:
  explicit EnvPool(EnvPoolConfig config);

  // Up to `count` free environments (lowest ids first) now owned by `worker`; fewer when the pool runs short.
  std::vector<EnvId> assign(const WorkerId& worker, std::size_t count);
  // Frees every environment of `worker`; returns them.
  std::vector<EnvId> release_all(const WorkerId& worker);
  // Frees one environment if `worker` owns it.
  bool release(const WorkerId& worker, EnvId env);

  bool contains(EnvId env) const { return env < slots_.size(); }
  bool owns(const WorkerId& worker, EnvId env) const { return contains(env) && slots_[env].owner == worker; }
  std::vector<EnvId> owned_by(const WorkerId& worker) const;
  const EnvSlot& slot(EnvId env) const;  // throws ans::Error on an unknown id
  // A new episode on `env` (scene "" keeps the current one). Throws on an unknown id or scene.
  void start_episode(EnvId env, const std::string& scene, std::uint64_t episode_id);

  std::size_t num_envs() const { return slots_.size(); }
  std::size_t num_free() const { return slots_.size() - num_assigned_; }
  std::size_t num_assigned() const { return num_assigned_; }
  const std::vector<std::string>& scenes() const { return config_.scenes; }

 private:
  EnvPoolConfig config_;
  std::vector<EnvSlot> slots_;
  std::size_t num_assigned_ = 0;
};

}  // namespace ans::service
