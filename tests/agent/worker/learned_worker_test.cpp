// The learned agent in the real processes: `ans agent --policy ans` against `ans server` (domain 167), as an
// acting worker and as a learning worker with no trainer listening (its samples have no reader; it must not stall);
// `ans eval --policy ans` over DDS equals `ans explore --policy ans` in-process (domain 169).
#include <gtest/gtest.h>

#include <cstdlib>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/files.h"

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

TEST(LearnedWorker, EvalOverDdsEqualsTheInProcessRun) {
  test::TempDir tmp("ans-learned-eval");
  const std::filesystem::path split = test::make_split(ANS_BIN, tmp.path, 1);
  ASSERT_FALSE(split.empty());
  const std::string domain = "169";
  const std::string common = " --policy ans --arch tiny --episodes 2 --envs 2 --steps 30 --map-size 256 ";
  const std::string explore = std::string(ANS_BIN) + " --log-level warn explore --scenes " + split.string() + common +
                              "--out " + (tmp.path / "explore").string() + " > /dev/null 2>&1";
  ASSERT_EQ(std::system(explore.c_str()), 0);
  test::ChildProcess host({ANS_BIN, "--log-level", "warn", "server", "--scenes", split.string(), "--envs", "2",
                           "--domain", domain, "--threads", "1"});
  ASSERT_NE(test::line_starting(host, "server "), "");
  const std::string eval = std::string(ANS_BIN) + " --log-level warn eval --scenes " + split.string() + common +
                           "--domain " + domain + " --wait 10 --report " + (tmp.path / "eval").string() +
                           " > /dev/null 2>&1";
  ASSERT_EQ(std::system(eval.c_str()), 0);
  EXPECT_EQ(host.stop(SIGTERM), 0);
  const nlohmann::json a = read_json_file(tmp.path / "explore" / "summary.json");
  const nlohmann::json b = read_json_file(tmp.path / "eval" / "metrics.json");
  ASSERT_EQ(a["episodes"].size(), 2u);
  ASSERT_EQ(b["episodes"].size(), 2u);
  for (std::size_t k = 0; k < 2; ++k) {
    EXPECT_EQ(a["episodes"][k]["episode_id"], b["episodes"][k]["episode_id"]);
    EXPECT_DOUBLE_EQ(a["episodes"][k]["cov_m2"].get<double>(), b["episodes"][k]["cov_m2"].get<double>()) << k;
    EXPECT_EQ(a["episodes"][k]["collisions"], b["episodes"][k]["collisions"]) << k;
  }
}

}  // namespace
}  // namespace ans
