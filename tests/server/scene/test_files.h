#pragma once
// Helpers for scene tests: a fresh temporary folder per test (removed when the test process exits) and tiny
// inline model files.
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "tests/support/scratch.h"

namespace ans::scene::testing {

inline std::filesystem::path make_temp_dir() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  auto dir = ans::testing::scratch_path("ans_scene_test_" + std::string(info->test_suite_name()) + "_" +
                                        info->name());
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

inline void write_file(const std::filesystem::path& p, const std::string& text) {
  std::ofstream f(p, std::ios::binary);
  f << text;
}


}  // namespace ans::scene::testing
