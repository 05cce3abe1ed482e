#pragma once
// Errors: exceptions for bad input (caught in main or at a service boundary), assertions for programmer errors.
#include <stdexcept>
#include <string>

namespace ans {

// Bad input from a user, a file or a peer. The message is one line that names the thing and the problem.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Throws ans::Error(what) when cond is false. For validating input, not for invariants (use assert).
// The const char* overload builds no string unless it throws, so checks in step loops allocate nothing; messages
// formatted with numbers belong in `if (!cond) throw Error(...)` there.
inline void require(bool cond, const char* what) {
  if (!cond) throw Error(what);
}
inline void require(bool cond, const std::string& what) {
  if (!cond) throw Error(what);
}

}  // namespace ans
