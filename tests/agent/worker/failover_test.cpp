// Two `ans server`s on one domain and two `ans agent`s (domain 192, issue 15's must-show): each worker gets its
// envs from one server; after kill -9 of the first server neither worker exits, and the second serves both (4/4)
// within 15 s. A SIGTERMed server hands its worker off to the other within 2 s (domain 193).
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>

#include <chrono>
#include <thread>

#include "server/service/worker_client.h"
#include "tests/eval/processes.h"
#include "tests/server/service/server_watch.h"

namespace ans {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

bool running(pid_t pid) { return ::waitpid(pid, nullptr, WNOHANG) == 0; }

using test::server_reaches;

std::vector<std::string> server_args(const std::string& split, const std::string& name, int envs,
                                     const std::string& domain) {
  return {ANS_BIN, "--log-level", "warn", "server", "--scenes", split, "--envs", std::to_string(envs), "--name", name,
          "--domain", domain, "--threads", "1"};
}
std::vector<std::string> agent_args(const std::string& domain, const std::string& seed) {
  return {ANS_BIN, "--log-level", "warn", "agent", "--policy", "random", "--envs", "2", "--steps", "300",
          "--map-size", "240", "--domain", domain, "--threads", "1", "--seed", seed};
}

TEST(Failover, AfterKill9OfOneServerTheOtherServesBothWorkers) {
  test::TempDir tmp("ans-failover");
  const std::filesystem::path split = test::make_split(ANS_BIN, tmp.path, 1);
  ASSERT_FALSE(split.empty());
  const std::string domain = "192";
  dds::DdsConfig c;
  c.domain_id = 192;
  service::WorkerClient observer(c);

  // s1 first, so the first worker joins it (the only server); then s2, which the second worker takes (4 free
  // against none). Each worker's envs come from one server.
  test::ChildProcess s1(server_args(split.string(), "s1", 2, domain));
  ASSERT_NE(test::line_starting(s1, "server "), "");
  ASSERT_TRUE(server_reaches(observer, "s1", [](const auto&) { return true; }, 10s));
  test::ChildProcess w1(agent_args(domain, "1"));
  const std::string j1 = test::line_starting(w1, "agent ");
  ASSERT_NE(j1.find(" joined s1: 2 envs"), std::string::npos) << j1;
  test::ChildProcess s2(server_args(split.string(), "s2", 4, domain));
  ASSERT_NE(test::line_starting(s2, "server "), "");
  ASSERT_TRUE(server_reaches(observer, "s2", [](const auto&) { return true; }, 10s));
  ASSERT_TRUE(server_reaches(observer, "s1", [](const auto& s) { return s.envs_free == 0; }, 10s));
  test::ChildProcess w2(agent_args(domain, "2"));
  const std::string j2 = test::line_starting(w2, "agent ");
  ASSERT_NE(j2.find(" joined s2: 2 envs"), std::string::npos) << j2;
  ASSERT_TRUE(server_reaches(observer, "s1", [](const auto& s) { return s.envs_assigned == 2; }, 10s));
  ASSERT_TRUE(server_reaches(observer, "s2", [](const auto& s) { return s.envs_assigned == 2; }, 10s));

  std::this_thread::sleep_for(1500ms);  // mid-episode
  const auto t0 = Clock::now();
  EXPECT_EQ(s1.stop(SIGKILL), 128 + SIGKILL);
  const bool moved = server_reaches(observer, "s2", [](const auto& s) { return s.envs_assigned == 4 && s.workers == 2; }, 15s);
  const double seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  EXPECT_TRUE(moved) << "s2 did not serve both workers within 15 s";
  std::printf("s2 served both workers (4/4 envs) %.2f s after kill -9 of s1\n", seconds);
  EXPECT_TRUE(running(w1.pid()));
  EXPECT_TRUE(running(w2.pid()));
  std::this_thread::sleep_for(1s);  // and they step there
  EXPECT_TRUE(running(w1.pid()));
  EXPECT_TRUE(running(w2.pid()));

  EXPECT_EQ(w1.stop(SIGINT), 0);
  EXPECT_EQ(w2.stop(SIGINT), 0);
  const std::string end1 = test::line_starting(w1, "agent "), end2 = test::line_starting(w2, "agent ");
  // The first one moved, the second was not disturbed.
  EXPECT_NE(end1.find(" in 1 failovers"), std::string::npos) << end1;
  EXPECT_NE(end2.find(" in 0 failovers"), std::string::npos) << end2;
  EXPECT_EQ(s2.stop(SIGTERM), 0);
}

TEST(Failover, ASigtermedServerHandsItsWorkerOffWithinTwoSeconds) {
  test::TempDir tmp("ans-handoff");
  const std::filesystem::path split = test::make_split(ANS_BIN, tmp.path, 1);
  ASSERT_FALSE(split.empty());
  const std::string domain = "193";
  dds::DdsConfig c;
  c.domain_id = 193;
  service::WorkerClient observer(c);
  test::ChildProcess s1(server_args(split.string(), "s1", 2, domain));
  ASSERT_NE(test::line_starting(s1, "server "), "");
  ASSERT_TRUE(server_reaches(observer, "s1", [](const auto&) { return true; }, 10s));
  test::ChildProcess w(agent_args(domain, "1"));  // only s1 exists: it joins s1
  const std::string joined = test::line_starting(w, "agent ");
  ASSERT_NE(joined.find(" joined s1"), std::string::npos) << joined;
  test::ChildProcess s2(server_args(split.string(), "s2", 2, domain));
  ASSERT_NE(test::line_starting(s2, "server "), "");
  ASSERT_TRUE(server_reaches(observer, "s2", [](const auto&) { return true; }, 10s));

  const auto t0 = Clock::now();
  ::kill(s1.pid(), SIGTERM);
  const bool moved = server_reaches(observer, "s2", [](const auto& s) { return s.envs_assigned == 2; }, 10s);
  const double seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  EXPECT_TRUE(moved);
  // The observer sees s2's status once a second: the move itself is faster than what this can resolve.
  EXPECT_LT(seconds, 2.0 + 1.0) << "handed off after " << seconds << " s";
  std::printf("the worker was on s2 %.2f s after SIGTERM to s1 (status period 1 s)\n", seconds);
  EXPECT_EQ(s1.wait(), 0);
  EXPECT_TRUE(running(w.pid()));
  EXPECT_EQ(w.stop(SIGINT), 0);
  const std::string end = test::line_starting(w, "agent ");
  EXPECT_NE(end.find(" in 1 failovers"), std::string::npos) << end;
  EXPECT_EQ(s2.stop(SIGTERM), 0);
}

}  // namespace
}  // namespace ans
