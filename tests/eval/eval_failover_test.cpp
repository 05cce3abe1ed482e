// `ans eval` whose server is killed mid-run (domain 194): it moves to the other server serving the split, runs the
// lost episodes again there, and its report is complete, with the retried episodes marked.
#include <gtest/gtest.h>
#include <signal.h>

#include <nlohmann/json.hpp>
#include <memory>
#include <thread>

#include "common/files.h"
#include "dds/endpoint.h"
#include "dds/topics.h"
#include "idl/stepPubSubTypes.h"
#include "server/service/worker_client.h"
#include "tests/eval/processes.h"
#include "tests/server/service/server_watch.h"

namespace ans {
namespace {

using namespace std::chrono_literals;

using test::server_reaches;

// After the kill: the eval ends well, every episode complete, the cut-off ones run again on s2 and marked.
void finish(test::ChildProcess& eval, test::ChildProcess& s2, const std::filesystem::path& report) {
  EXPECT_NE(test::line_starting(eval, "eval: "), "");
  ASSERT_EQ(eval.wait(), 0);
  const nlohmann::json metrics = read_json_file(report / "metrics.json");
  ASSERT_EQ(metrics["episodes"].size(), 4u);
  int retried = 0;
  for (const auto& e : metrics["episodes"]) {
    EXPECT_EQ(e["steps"].get<int>(), 500) << e.dump();
    if (e.contains("attempts")) {
      EXPECT_EQ(e["attempts"].get<int>(), 2) << e.dump();
      ++retried;
    }
  }
  const nlohmann::json& run = metrics["run"];
  EXPECT_EQ(run["failovers"].get<int>(), 1);
  EXPECT_EQ(run["servers"], nlohmann::json::array({"s1", "s2"}));
  EXPECT_GE(retried, 1);
  EXPECT_EQ(run["retried_episodes"].get<int>(), retried);
  const std::string html = read_text_file(report / "index.html");
  EXPECT_NE(html.find("(retried: run 2)"), std::string::npos);
  EXPECT_EQ(s2.stop(SIGTERM), 0);
}

TEST(EvalFailover, LostEpisodesAreRunAgainOnTheOtherServerAndMarked) {
  test::TempDir tmp("ans-eval-failover");
  const std::filesystem::path split = test::make_split(ANS_BIN, tmp.path, 2);
  ASSERT_FALSE(split.empty());
  const std::string domain = "194";
  dds::DdsConfig c;
  c.domain_id = 194;
  service::WorkerClient observer(c);
  auto server = [&](const std::string& name) {
    return std::vector<std::string>{ANS_BIN, "--log-level", "warn", "server", "--scenes", split.string(), "--envs",
                                    "2", "--name", name, "--domain", domain, "--seed", "3", "--threads", "1"};
  };
  test::ChildProcess s1(server("s1"));
  ASSERT_NE(test::line_starting(s1, "server "), "");
  ASSERT_TRUE(server_reaches(observer, "s1", [](const auto&) { return true; }, 10s));
  const std::filesystem::path report = tmp.path / "report";
  {
    // A step request is sent only for episodes in progress (resets go on another topic): the first one this
    // reader gets says the eval is inside its first episodes, 500 steps from their end. The eval is frozen there,
    // so however slowly s2 starts on a loaded machine, the kill below cuts those episodes off (killing s1 after
    // some progress line let a fast eval finish every episode on s1 while s2 was still loading its scenes).
    auto spy = std::make_unique<dds::Participant>(c);
    auto steps = std::make_unique<dds::Reader<msg::StepRequestPubSubType>>(*spy, dds::topics::kStepRequest,
                                                                           dds::profiles::kRequestReader);
    test::ChildProcess eval({ANS_BIN, "--log-level", "warn", "eval", "--scenes", split.string(), "--episodes", "4",
                             "--steps", "500", "--envs", "2", "--policy", "random", "--map-size", "240", "--seed",
                             "3", "--report", report.string(), "--domain", domain, "--threads", "1"});
    const std::string started = test::line_starting(eval, "eval ");
    ASSERT_NE(started.find(" on s1:"), std::string::npos) << started;
    msg::StepRequest first;
    ASSERT_TRUE(steps->take_wait(first, 60s)) << "no step request from the eval";
    ASSERT_EQ(::kill(eval.pid(), SIGSTOP), 0);
    steps.reset();
    spy.reset();
    test::ChildProcess s2(server("s2"));
    ASSERT_NE(test::line_starting(s2, "server "), "");
    ASSERT_TRUE(server_reaches(observer, "s2", [](const auto&) { return true; }, 10s));
    EXPECT_EQ(s1.stop(SIGKILL), 128 + SIGKILL);
    ASSERT_EQ(::kill(eval.pid(), SIGCONT), 0);
    finish(eval, s2, report);
  }
}

}  // namespace
}  // namespace ans
