#pragma once
// Scratch paths a test process makes under the temp folder, removed when the process exits normally, so repeated
// runs (ctest --repeat, CI) leave nothing behind. Only the process that registered a path removes it: a forked
// child that returns through exit() must not delete its parent's files.
#include <unistd.h>

#include <filesystem>
#include <set>
#include <string>
#include <system_error>

namespace ans::testing {

class ScratchPaths {
 public:
  ~ScratchPaths() {
    if (::getpid() != owner_) return;
    for (const auto& p : paths_) {
      std::error_code ec;
      std::filesystem::remove_all(p, ec);
    }
  }
  const std::filesystem::path& add(std::filesystem::path p) { return *paths_.insert(std::move(p)).first; }

 private:
  pid_t owner_ = ::getpid();
  std::set<std::filesystem::path> paths_;
};

inline ScratchPaths& scratch_paths() {
  static ScratchPaths paths;
  return paths;
}

// `name` under the temp folder with the pid before its extension, so parallel ctest processes do not collide;
// removed at exit.
inline std::filesystem::path scratch_path(const std::string& name) {
  const std::filesystem::path n(name);
  const auto tagged = n.stem().string() + "_" + std::to_string(::getpid()) + n.extension().string();
  return scratch_paths().add(std::filesystem::temp_directory_path() / tagged);
}

}  // namespace ans::testing
