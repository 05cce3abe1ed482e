#pragma once
// Why the server refused a request. Mirrors ans::msg::ErrorCode (idl/control.idl) one to one.
#include <optional>
#include <string>

namespace ans::service {

enum class RejectCode {
  kUnknownEnv,
  kBadAction,
  kNotOwner,
  kMalformed,
  kOversize,
  kNoSession,
  kStale,
  kNoCapacity,
  kNotServing,
};

struct Rejection {
  RejectCode code;
  std::string reason;  // one line naming the request and the problem
};

const char* to_string(RejectCode code);

}  // namespace ans::service
