// The learned agent in the real processes: `ans agent --policy ans` against `ans server` (domain 167), as an
// acting worker and as a learning worker with no trainer listening (its samples have no reader; it must not stall).
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "tests/eval/processes.h"

namespace ans {
namespace {

std::vector<std::string> agent(const std::string& domain, std::vector<std::string> extra) {
  std::vector<std::string> argv{ANS_BIN,      "--log-level", "warn", "agent",      "--policy", "ans", "--arch",
                                "tiny",       "--envs",      "2",    "--steps",    "30",       "--episodes", "1",
                                "--map-size", "256",         "--domain", domain,   "--threads", "1", "--wait", "10"};
  argv.insert(argv.end(), extra.begin(), extra.end());
  return argv;
}

TEST(LearnedWorker, ActsAndTrainsOverDds) {
  test::TempDir tmp("ans-learned-worker");
  const std::filesystem::path split = test::make_split(ANS_BIN, tmp.path, 1);
  ASSERT_FALSE(split.empty());
  const std::string domain = "167";
  test::ChildProcess host({ANS_BIN, "--log-level", "warn", "server", "--scenes", split.string(), "--envs", "2",
                           "--domain", domain, "--threads", "1"});
  ASSERT_NE(test::line_starting(host, "server "), "");
  for (const bool train : {false, true}) {
    test::ChildProcess worker(agent(domain, train ? std::vector<std::string>{"--train"} : std::vector<std::string>{}));
    const std::string joined = test::line_starting(worker, "agent ");
    EXPECT_NE(joined.find(" joined "), std::string::npos) << joined;
    const std::string summary = test::line_starting(worker, "agent ");
    EXPECT_NE(summary.find(": 2 episodes"), std::string::npos) << summary;
    if (train) {
      const std::string link = test::line_starting(worker, "trainer link: ");
      EXPECT_NE(link.find("step samples sent"), std::string::npos) << link;
    }
    EXPECT_EQ(worker.wait(), 0);
  }
  EXPECT_EQ(host.stop(SIGTERM), 0);
}

}  // namespace
}  // namespace ans
