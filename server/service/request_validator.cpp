#include "server/service/request_validator.h"

#include <string>
#include <vector>

namespace ans::service {

std::optional<Rejection> validate_step(const StepRequestView& r, const SessionManager& sessions) {
  const std::string who = "step request " + std::to_string(r.request_id) + " from " + std::string(r.sender);
  auto reject = [&](RejectCode code, const std::string& why) {
    return std::optional<Rejection>(Rejection{code, who + ": " + why});
  };
  const Session* s = sessions.find(std::string(r.sender));
  if (s == nullptr) return reject(RejectCode::kNoSession, "the worker has not joined");
  if (r.claimed != r.sender) {
    return reject(RejectCode::kNotOwner, "claims to be worker '" + std::string(r.claimed) + "'");
  }
  if (r.env_ids.empty()) return reject(RejectCode::kMalformed, "empty batch");
  if (r.env_ids.size() != r.actions.size()) {
    return reject(RejectCode::kMalformed, "truncated: " + std::to_string(r.env_ids.size()) + " env ids but " +
                                              std::to_string(r.actions.size()) + " actions");
  }
  const std::size_t cap = sessions.config().max_envs_per_worker;
  if (r.env_ids.size() > cap) {
    return reject(RejectCode::kOversize,
                  std::to_string(r.env_ids.size()) + " environments, at most " + std::to_string(cap));
  }
  if (s->last_seq && r.seq <= *s->last_seq) {
    return reject(RejectCode::kStale, "sequence " + std::to_string(r.seq) + " after " + std::to_string(*s->last_seq));
  }
  const EnvPool& pool = sessions.pool();
  std::vector<bool> seen(pool.num_envs(), false);
  for (std::size_t i = 0; i < r.env_ids.size(); ++i) {
    const EnvId env = r.env_ids[i];
    if (!pool.contains(env)) {
      return reject(RejectCode::kUnknownEnv, "unknown environment id " + std::to_string(env) + " (server has " +
                                                 std::to_string(pool.num_envs()) + ")");
    }
    if (!pool.owns(s->worker, env)) {
      return reject(RejectCode::kNotOwner, "environment " + std::to_string(env) + " is not assigned to it");
    }
    if (seen[env]) return reject(RejectCode::kMalformed, "environment " + std::to_string(env) + " appears twice");
    seen[env] = true;
    if (r.actions[i] >= kNumActions) {
      return reject(RejectCode::kBadAction, "action " + std::to_string(r.actions[i]) + " for environment " +
                                                std::to_string(env) + " is outside 0.." +
                                                std::to_string(kNumActions - 1));
    }
  }
  return std::nullopt;
}

}  // namespace ans::service
