#pragma once
// What every fuzz target shares: ans::Error is the one accepted way to reject input (a one-line error naming the
// thing); any other exception escaping a parser is a finding and aborts the run, as a crash does.
#include <unistd.h>

#include <cstdint>
#include <exception>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <span>
#include <string>
#include <system_error>

#include "common/error.h"
#include "tests/support/scratch.h"

namespace ans::fuzz {

template <typename F>
void accept_errors(F&& body) {
  try {
    body();
  } catch (const Error&) {
    // the documented rejection
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fuzz: an exception other than ans::Error escaped: %s\n", e.what());
    std::abort();
  }
}

// A per-process scratch file with the given extension holding `bytes` (parsers that take paths).
inline std::filesystem::path scratch_file(std::span<const std::uint8_t> bytes, const std::string& ext) {
  const auto path = std::filesystem::temp_directory_path() /
                    ("ans-fuzz-" + std::to_string(::getpid()) + ext);
  ans::testing::scratch_paths().add(path);  // removed at exit; a crash keeps it beside libFuzzer's artifact
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  return path;
}

inline std::string read_bytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

}  // namespace ans::fuzz
