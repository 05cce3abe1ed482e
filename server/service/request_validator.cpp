#include "server/service/request_validator.h"

#include <algorithm>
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

std::optional<Rejection> validate_control(const ControlView& c, const SessionManager& sessions) {
  const std::string sender(c.sender);
  const std::string what = c.kind == kControlReset ? "reset " : "control ";
  const std::string who = what + std::to_string(c.request_id) + " from " + sender;
  auto reject = [&](RejectCode code, const std::string& why) {
    return std::optional<Rejection>(Rejection{code, who + ": " + why});
  };
  if (c.claimed != c.sender) return reject(RejectCode::kNotOwner, "claims to be worker '" + std::string(c.claimed) + "'");
  if (c.env_ids.size() > kMaxControlEnvs) {
    return reject(RejectCode::kOversize, std::to_string(c.env_ids.size()) + " env ids, at most " +
                                             std::to_string(kMaxControlEnvs));
  }
  const EnvPool& pool = sessions.pool();
  switch (c.kind) {
    case kControlJoin:
    case kControlGoodbye: return std::nullopt;
    case kControlReset: {
      if (sessions.find(sender) == nullptr) return reject(RejectCode::kNoSession, "not joined");
      if (c.env_ids.empty()) return reject(RejectCode::kMalformed, "no environment");
      for (std::uint32_t env : c.env_ids) {
        if (!pool.contains(env)) return reject(RejectCode::kUnknownEnv, "unknown environment id " + std::to_string(env));
        if (!pool.owns(sender, env)) {
          return reject(RejectCode::kNotOwner, "environment " + std::to_string(env) + " is not assigned to it");
        }
      }
      const std::string scene(c.scene);
      if (!scene.empty() && std::find(pool.scenes().begin(), pool.scenes().end(), scene) == pool.scenes().end())
        return reject(RejectCode::kMalformed, "scene '" + scene + "' is not served here");
      return std::nullopt;
    }
    case kControlRelease:
      for (std::uint32_t env : c.env_ids) {
        if (!pool.owns(sender, env)) {
          return reject(RejectCode::kNotOwner, "environment " + std::to_string(env) + " is not assigned to it");
        }
      }
      return std::nullopt;
    default: break;
  }
  return reject(RejectCode::kMalformed, "control kind " + std::to_string(c.kind) + " is not a worker request");
}

}  // namespace ans::service
