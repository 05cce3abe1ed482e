// The wire contract with a second DDS vendor (domain 197): a client built only against Eclipse Cyclone DDS 0.10
// (tests/dds/cyclone/cyclone_client.c) joins an `ans server`, gets the answer to its first reset (no re-send) and
// steps 4 envs x 50 steps with every batch checked; JOIN to ASSIGN under 0.5 s. Three clients in a row.
#include <gtest/gtest.h>
#include <signal.h>

#include <cstdlib>
#include <string>

#include "tests/eval/processes.h"

namespace ans {
namespace {

TEST(CycloneClient, JoinsResetsAndStepsFourEnvsThroughTheServer) {
  test::TempDir tmp("ans-cyclone");
  const std::filesystem::path split = test::make_split(ANS_BIN, tmp.path, 1);
  ASSERT_FALSE(split.empty());
  test::ChildProcess server({ANS_BIN, "--log-level", "warn", "server", "--scenes", split.string(), "--envs", "4",
                             "--name", "ans-cyclone", "--domain", "197", "--threads", "1"});
  ASSERT_NE(test::line_starting(server, "server "), "");
  for (int run = 0; run < 3; ++run) {
    test::ChildProcess client({ANS_CYCLONE_CLIENT, "197", "4", "50"});
    const std::string line = test::line_starting(client, "cyclone client: ");
    EXPECT_EQ(client.wait(), 0) << line;
    ASSERT_NE(line.find("50 steps x 4 envs ok"), std::string::npos) << line;
    const auto at = line.find("join->assign ");
    ASSERT_NE(at, std::string::npos) << line;
    const double join_ms = std::strtod(line.c_str() + at + 13, nullptr);
    EXPECT_LT(join_ms, 500.0) << line;
    std::printf("%s\n", line.c_str());
  }
  EXPECT_EQ(server.stop(SIGTERM), 0);
}

// Both ends on loopback only (issue 15: a Cyclone client restricted to `lo` never matched, since the server
// announced only its other interface): the server with `--interface lo`, the client with Cyclone's own interface
// setting (domain 196).
TEST(CycloneClient, OnLoopbackOnlyWithTheServerPinnedThere) {
  test::TempDir tmp("ans-cyclone-lo");
  const std::filesystem::path split = test::make_split(ANS_BIN, tmp.path, 1);
  ASSERT_FALSE(split.empty());
  test::ChildProcess server({ANS_BIN, "--log-level", "warn", "server", "--scenes", split.string(), "--envs", "4",
                             "--name", "ans-cyclone-lo", "--domain", "196", "--threads", "1", "--interface", "lo"});
  ASSERT_NE(test::line_starting(server, "server "), "");
  test::ChildProcess client({"env",
                             "CYCLONEDDS_URI=<CycloneDDS><Domain><General><Interfaces><NetworkInterface name=\"lo\" "
                             "multicast=\"true\"/></Interfaces></General></Domain></CycloneDDS>",
                             ANS_CYCLONE_CLIENT, "196", "4", "20"});
  const std::string line = test::line_starting(client, "cyclone client: ");
  EXPECT_EQ(client.wait(), 0) << line;
  EXPECT_NE(line.find("20 steps x 4 envs ok"), std::string::npos) << line;
  EXPECT_EQ(server.stop(SIGTERM), 0);
}

}  // namespace
}  // namespace ans
