#include "server/service/sessions.h"

#include <algorithm>

#include "common/error.h"
#include "common/log.h"

namespace ans::service {

const char* to_string(RejectCode code) {
  switch (code) {
    case RejectCode::kUnknownEnv: return "unknown-env";
    case RejectCode::kBadAction: return "bad-action";
    case RejectCode::kNotOwner: return "not-owner";
    case RejectCode::kMalformed: return "malformed";
    case RejectCode::kOversize: return "oversize";
    case RejectCode::kNoSession: return "no-session";
    case RejectCode::kStale: return "stale";
    case RejectCode::kNoCapacity: return "no-capacity";
    case RejectCode::kNotServing: return "not-serving";
  }
  return "?";
}

const char* to_string(LeaveReason reason) {
  switch (reason) {
    case LeaveReason::kGoodbye: return "goodbye";
    case LeaveReason::kLivelinessLost: return "liveliness lost";
    case LeaveReason::kUnmatched: return "unmatched";
    case LeaveReason::kShutdown: return "shutdown";
  }
  return "?";
}

void SessionConfig::validate() const {
  require(max_envs_per_worker >= 1, "sessions: max_envs_per_worker must be >= 1");
  require(max_workers >= 1, "sessions: max_workers must be >= 1");
}

SessionManager::SessionManager(EnvPool& pool, SessionConfig config) : pool_(pool), config_(config) {
  config_.validate();
}

std::optional<Rejection> SessionManager::check_join(const WorkerId& worker, std::size_t count, std::size_t min_count,
                                                    std::size_t reserved) const {
  const std::string who = "join from worker " + worker;
  if (worker.empty()) return Rejection{RejectCode::kMalformed, "join with an empty worker id"};
  const Session* s = find(worker);
  const std::size_t have = s != nullptr ? s->envs.size() : 0;
  if (count == 0 || have + count > config_.max_envs_per_worker) {
    return Rejection{RejectCode::kOversize, who + ": asks for " + std::to_string(count) + " environments (has " +
                                                std::to_string(have) + ", at most " +
                                                std::to_string(config_.max_envs_per_worker) + " per worker)"};
  }
  if (min_count > count) {
    return Rejection{RejectCode::kMalformed, who + ": asks for at least " + std::to_string(min_count) + " of " +
                                                 std::to_string(count) + " environments"};
  }
  if (s == nullptr && sessions_.size() >= config_.max_workers) {
    return Rejection{RejectCode::kNoCapacity,
                     who + ": the server already has " + std::to_string(sessions_.size()) + " workers"};
  }
  const std::size_t free = available(reserved);
  if (pool_.num_free() == 0) {
    return Rejection{RejectCode::kNoCapacity,
                     who + ": no free environment (" + std::to_string(pool_.num_envs()) + " all assigned)"};
  }
  if (free < std::max<std::size_t>(min_count, 1)) {
    return Rejection{RejectCode::kNoCapacity,
                     who + ": asks for " + (min_count > 1 ? "at least " + std::to_string(min_count) : "1") +
                         " environment" + (min_count > 1 ? "s" : "") + ", " + std::to_string(free) + " of " +
                         std::to_string(pool_.num_envs()) + " free" +
                         (reserved > 0 ? " (" + std::to_string(reserved) + " more promised to joins in progress)"
                                       : "")};
  }
  return std::nullopt;
}

SessionManager::JoinResult SessionManager::join(const WorkerId& worker, std::size_t count, std::size_t min_count,
                                                std::size_t reserved) {
  JoinResult r;
  r.rejection = check_join(worker, count, min_count, reserved);
  if (r.rejection) return r;
  Session* s = find(worker);
  if (s == nullptr) {
    s = &sessions_[worker];
    s->worker = worker;
  }
  r.assigned = pool_.assign(worker, std::min(count, available(reserved)));
  s->envs.insert(s->envs.end(), r.assigned.begin(), r.assigned.end());
  log::info("service", "worker ", worker, " joined: ", r.assigned.size(), " of ", count, " environments, ",
            pool_.num_free(), " free");
  return r;
}

std::vector<EnvId> SessionManager::leave(const WorkerId& worker, LeaveReason reason) {
  auto it = sessions_.find(worker);
  if (it == sessions_.end()) return {};
  sessions_.erase(it);
  std::vector<EnvId> freed = pool_.release_all(worker);
  log::info("service", "worker ", worker, " left (", to_string(reason), "): ", freed.size(),
            " environments back in the pool, ", pool_.num_free(), " free");
  return freed;
}

bool SessionManager::release(const WorkerId& worker, EnvId env) {
  Session* s = find(worker);
  if (s == nullptr || !pool_.release(worker, env)) return false;
  s->envs.erase(std::remove(s->envs.begin(), s->envs.end(), env), s->envs.end());
  return true;
}

std::vector<WorkerId> SessionManager::workers() const {
  std::vector<WorkerId> out;
  for (const auto& [w, s] : sessions_) out.push_back(w);
  return out;
}

const Session* SessionManager::find(const WorkerId& worker) const {
  auto it = sessions_.find(worker);
  return it == sessions_.end() ? nullptr : &it->second;
}

Session* SessionManager::find(const WorkerId& worker) {
  auto it = sessions_.find(worker);
  return it == sessions_.end() ? nullptr : &it->second;
}

}  // namespace ans::service
