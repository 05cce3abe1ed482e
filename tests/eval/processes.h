#pragma once
// Test helpers for multi-process runs of build/ans: a small generated split in a temporary folder, and waiting for
// a child's stdout line.
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "tests/dds/child_process.h"

namespace ans::test {

// A temporary folder removed on destruction.
struct TempDir {
  std::filesystem::path path;
  explicit TempDir(const std::string& name)
      : path(std::filesystem::temp_directory_path() / (name + "-" + std::to_string(::getpid()))) {
    std::filesystem::remove_all(path);
    std::filesystem::create_directories(path);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path, ec);
  }
};

// `ans scenes generate`: `count` small scenes with 3 PointNav episodes each into DIR/val. Returns DIR/val.
inline std::filesystem::path make_split(const std::string& ans, const std::filesystem::path& dir, int count) {
  const std::string cmd = ans + " --log-level warn scenes generate --split val --count " + std::to_string(count) +
                          " --size small --triangles 5000 --no-textures --episodes 3 --seed 5 --out " +
                          dir.string() + " > /dev/null";
  if (std::system(cmd.c_str()) != 0) return {};
  return dir / "val";
}

// Reads lines until one starts with `prefix`; returns it ("" at EOF).
inline std::string line_starting(ChildProcess& p, const std::string& prefix) {
  for (std::string l = p.line();; l = p.line()) {
    if (l.empty() || l.rfind(prefix, 0) == 0) return l;
  }
}

}  // namespace ans::test
