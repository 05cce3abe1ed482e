// SIGTERM -> the process deletes its participants and leaves nothing in /dev/shm. Domain id 104.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <set>

#include "tests/dds/child_process.h"

namespace ans::dds {
namespace {
namespace fs = std::filesystem;

std::set<std::string> shm_files() {
  std::set<std::string> out;
  for (const auto& e : fs::directory_iterator("/dev/shm")) out.insert(e.path().filename().string());
  return out;
}

// Files other live processes map (tests run in parallel and create their own segments meanwhile).
std::set<std::string> mapped_by_live_processes() {
  std::set<std::string> out;
  for (const auto& p : fs::directory_iterator("/proc")) {
    std::ifstream maps(p.path() / "maps");
    std::string line;
    while (std::getline(maps, line)) {
      const auto at = line.find("/dev/shm/");
      if (at != std::string::npos) out.insert(line.substr(at + 9));
    }
  }
  return out;
}

TEST(Shutdown, SigtermLeavesNothingInDevShm) {
  const std::set<std::string> before = shm_files();
  test::ChildProcess peer({ANS_DDS_PEER, "idle", "domain=104"});
  ASSERT_EQ(peer.line(), "ready");
  std::set<std::string> created;
  for (const std::string& f : shm_files()) {
    if (!before.count(f)) created.insert(f);
  }
  EXPECT_FALSE(created.empty()) << "the peer created no /dev/shm file: the test would prove nothing";
  EXPECT_EQ(peer.stop(SIGTERM), 0);

  const std::set<std::string> after = shm_files();
  const std::set<std::string> live = mapped_by_live_processes();
  std::vector<std::string> leaked;
  for (const std::string& f : created) {
    if (after.count(f) && !live.count(f)) leaked.push_back(f);
  }
  EXPECT_TRUE(leaked.empty()) << leaked.size() << " leaked, first: " << (leaked.empty() ? "" : leaked[0]);
}

}  // namespace
}  // namespace ans::dds
