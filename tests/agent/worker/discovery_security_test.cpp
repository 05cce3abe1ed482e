// The real processes with --discovery-server and --security: `ans server` + `ans agent` through `ans discovery`
// (domain 152, port 17152), and a secured server that a certified worker joins and a worker without certificates
// never finds (domain 153).
#include <gtest/gtest.h>

#include <cstdlib>
#include <string>
#include <vector>

#include "tests/eval/processes.h"

namespace ans {
namespace {

// Short episodes: with `--episodes 1` the agent leaves by itself, after one round (an episode per env).
std::vector<std::string> agent(const std::string& domain, std::vector<std::string> extra) {
  std::vector<std::string> argv{ANS_BIN, "--log-level", "warn", "agent",    "--policy", "random", "--envs",
                                "2",     "--steps",     "20",   "--episodes", "1",      "--map-size", "240",
                                "--domain", domain,     "--threads", "1"};
  argv.insert(argv.end(), extra.begin(), extra.end());
  return argv;
}

std::vector<std::string> server(const std::string& split, const std::string& domain,
                                std::vector<std::string> extra) {
  std::vector<std::string> argv{ANS_BIN,    "--log-level", "warn", "server", "--scenes", split, "--envs", "2",
                                "--domain", domain,        "--threads", "1"};
  argv.insert(argv.end(), extra.begin(), extra.end());
  return argv;
}

TEST(WorkerProcesses, JoinAndRunThroughADiscoveryServer) {
  test::TempDir tmp("ans-worker-discovery");
  const std::filesystem::path split = test::make_split(ANS_BIN, tmp.path, 1);
  ASSERT_FALSE(split.empty());
  const std::string domain = "152", address = "127.0.0.1:17152";
  test::ChildProcess discovery(
      {ANS_BIN, "discovery", "--address", "127.0.0.1", "--port", "17152", "--domain", domain});
  ASSERT_NE(test::line_starting(discovery, "discovery server on "), "");
  test::ChildProcess host(server(split.string(), domain, {"--discovery-server", address}));
  ASSERT_NE(test::line_starting(host, "server "), "");

  test::ChildProcess worker(agent(domain, {"--discovery-server", address, "--wait", "10"}));
  const std::string joined = test::line_starting(worker, "agent ");
  EXPECT_NE(joined.find(" joined "), std::string::npos) << joined;
  const std::string summary = test::line_starting(worker, "agent ");
  EXPECT_NE(summary.find(": 2 episodes"), std::string::npos) << summary;
  EXPECT_EQ(worker.wait(), 0);
  EXPECT_EQ(host.stop(SIGTERM), 0);
  EXPECT_EQ(discovery.stop(SIGTERM), 0);
}

TEST(WorkerProcesses, SecuredServerServesOnlyCertifiedWorkers) {
  test::TempDir tmp("ans-worker-security");
  const std::filesystem::path split = test::make_split(ANS_BIN, tmp.path, 1);
  ASSERT_FALSE(split.empty());
  const std::string certs = (tmp.path / "certs").string();
  ASSERT_EQ(std::system((std::string(ANS_SOURCE_DIR) + "/scripts/make-certs.sh '" + certs + "' > /dev/null").c_str()),
            0);
  const std::string domain = "153";
  test::ChildProcess host(server(split.string(), domain, {"--security", certs}));
  ASSERT_NE(test::line_starting(host, "server "), "");

  // Without certificates: it never sees the server, so it gets no environments and gives up.
  test::ChildProcess intruder(agent(domain, {"--wait", "3"}));
  EXPECT_EQ(test::line_starting(intruder, "agent "), "") << "a worker without certificates joined";
  EXPECT_NE(intruder.wait(), 0);

  test::ChildProcess worker(agent(domain, {"--security", certs, "--wait", "10"}));
  const std::string joined = test::line_starting(worker, "agent ");
  EXPECT_NE(joined.find(" joined "), std::string::npos) << joined;
  const std::string summary = test::line_starting(worker, "agent ");
  EXPECT_NE(summary.find(": 2 episodes"), std::string::npos) << summary;
  EXPECT_EQ(worker.wait(), 0);
  EXPECT_EQ(host.stop(SIGTERM), 0);
}

}  // namespace
}  // namespace ans
