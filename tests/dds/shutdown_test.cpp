// SIGTERM -> the process deletes its participants and leaves nothing in /dev/shm. Domain id 104.
#include <gtest/gtest.h>

#include <filesystem>
#include <set>

#include "tests/dds/child_process.h"
#include "tests/dds/shm_files.h"

namespace ans::dds {
namespace {

// Only the peer's own files count: tests running in parallel create (and SIGKILL tests leave) files meanwhile.
TEST(Shutdown, SigtermLeavesNothingInDevShm) {
  test::ChildProcess peer({ANS_DDS_PEER, "idle", "domain=104"});
  ASSERT_EQ(peer.line(), "ready");
  const std::set<std::string> own = test::shm_files_of(peer.pid());
  EXPECT_FALSE(own.empty()) << "the peer uses no /dev/shm file: the test would prove nothing";
  EXPECT_EQ(peer.stop(SIGTERM), 0);

  const std::set<std::string> in_use = test::shm_files_in_use();
  std::vector<std::string> leaked;
  for (const std::string& f : own) {
    if (std::filesystem::exists("/dev/shm/" + f) && !in_use.count(f)) leaked.push_back(f);
  }
  EXPECT_TRUE(leaked.empty()) << leaked.size() << " leaked, first: " << (leaked.empty() ? "" : leaked[0]);
}

}  // namespace
}  // namespace ans::dds
