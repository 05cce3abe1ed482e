#pragma once
// Checks a worker's step request before anything touches an environment. Plain C++ over spans, so it sees the
// DDS message without depending on it. A rejection names the request and the one reason.
#include <cstdint>
#include <optional>
#include <span>
#include <string_view>

#include "server/service/rejection.h"
#include "server/service/sessions.h"

namespace ans::service {

inline constexpr std::uint8_t kNumActions = 3;  // forward, turn left, turn right (= msg::kActionCount)

struct StepRequestView {
  std::string_view sender;   // participant the sample came from (DDS SampleInfo), authoritative
  std::string_view claimed;  // the request's own worker field; must equal sender
  std::uint64_t request_id = 0;
  std::uint64_t seq = 0;
  std::span<const std::uint32_t> env_ids;
  std::span<const std::uint8_t> actions;
};

// In order: session exists, claimed == sender, lists non-empty and of equal length (else truncated), not over
// the per-worker cap (oversize), sequence increases, every env id known, owned by the sender, not repeated,
// every action in the set.
std::optional<Rejection> validate_step(const StepRequestView& request, const SessionManager& sessions);

// A worker's episode control (idl/control.idl EpisodeControl), the fields the checks need. kind is the wire's
// ControlKind value (0 JOIN, 1 ASSIGN, 2 RESET, 3 RELEASE, 4 GOODBYE; anything else is malformed).
struct ControlView {
  std::string_view sender, claimed;
  std::uint64_t request_id = 0;
  std::uint32_t kind = 0;
  std::span<const std::uint32_t> env_ids;
  std::string_view scene;  // RESET: "" = keep
};
inline constexpr std::uint32_t kControlJoin = 0, kControlAssign = 1, kControlReset = 2, kControlRelease = 3,
                               kControlGoodbye = 4;
inline constexpr std::size_t kMaxControlEnvs = 16;  // = msg::kMaxEnvsPerBatch

// In order: claimed == sender, at most kMaxControlEnvs ids, a worker request kind; RESET: joined, non-empty, every
// id known and owned, the scene served (scenes: the pool's); RELEASE: every id owned. JOIN and GOODBYE need nothing
// more here (the session manager decides a join). Nothing is changed.
std::optional<Rejection> validate_control(const ControlView& control, const SessionManager& sessions);

}  // namespace ans::service
