#pragma once
// Worker sessions over an EnvPool: join -> assign free environments; goodbye or liveliness lost -> release them.
// Plain C++, not thread-safe (driven by the service thread).
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <map>
#include <optional>
#include <vector>

#include "server/service/env_pool.h"
#include "server/service/rejection.h"

namespace ans::service {

struct SessionConfig {
  std::size_t max_envs_per_worker = 16;  // = msg::kMaxEnvsPerBatch: one request steps all of a worker's envs
  std::size_t max_workers = 32;          // = max_instances of the observation QoS profile
  void validate() const;                 // throws ans::Error
};

struct Session {
  WorkerId worker;
  std::vector<EnvId> envs;
  std::optional<std::uint64_t> last_seq;  // highest StepRequest sequence accepted
  std::uint64_t steps = 0;
};

enum class LeaveReason { kGoodbye, kLivelinessLost, kUnmatched, kShutdown };
const char* to_string(LeaveReason reason);

class SessionManager {
 public:
  SessionManager(EnvPool& pool, SessionConfig config);

  // A worker asks for `count` environments, and takes no fewer than `min_count` (0: any number from 1). A second
  // join adds to its session. `reserved` of the free environments are promised to other joins still being granted
  // (DdsService holds a join until the newcomer's readers match): they are not free for this one. Rejected when
  // the worker table is full, count is 0 or over the per-worker cap, min_count is over count, or fewer than
  // max(min_count, 1) environments are free (nothing is assigned then); the reason gives the free count.
  struct JoinResult {
    std::vector<EnvId> assigned;  // the newly assigned ones
    std::optional<Rejection> rejection;
  };
  JoinResult join(const WorkerId& worker, std::size_t count, std::size_t min_count = 0, std::size_t reserved = 0);
  // What join() would refuse now, without changing anything.
  std::optional<Rejection> check_join(const WorkerId& worker, std::size_t count, std::size_t min_count = 0,
                                      std::size_t reserved = 0) const;
  // Free environments not promised to `reserved` others.
  std::size_t available(std::size_t reserved) const {
    return pool_.num_free() > reserved ? pool_.num_free() - reserved : 0;
  }

  // Ends the session and frees its environments (idempotent: an unknown worker frees nothing).
  std::vector<EnvId> leave(const WorkerId& worker, LeaveReason reason);
  // Gives one environment back; false when the worker does not own it.
  bool release(const WorkerId& worker, EnvId env);

  const Session* find(const WorkerId& worker) const;
  Session* find(const WorkerId& worker);
  std::size_t num_workers() const { return sessions_.size(); }
  std::vector<WorkerId> workers() const;
  const EnvPool& pool() const { return pool_; }
  const SessionConfig& config() const { return config_; }

 private:
  EnvPool& pool_;
  SessionConfig config_;
  std::map<WorkerId, Session> sessions_;
};

}  // namespace ans::service
