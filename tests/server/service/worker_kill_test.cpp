// A worker process killed with SIGKILL: its environments go back to the pool within 2 s. Domain id 113.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <thread>

#include "server/service/dds_service.h"
#include "server/service/worker_client.h"

namespace ans::service {
namespace {
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

TEST(WorkerKill, EnvironmentsReleasedWithinTwoSeconds) {
  ServiceConfig c;
  c.dds.domain_id = 113;
  c.pool = EnvPoolConfig{4, {"s"}};
  DdsService service(c, nullptr);
  service.start();

  int out[2];
  ASSERT_EQ(::pipe(out), 0);
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    ::dup2(out[1], 1);
    ::execl(ANS_SERVICE_WORKER_PEER, ANS_SERVICE_WORKER_PEER, "113", "3", nullptr);
    std::_Exit(127);
  }
  ::close(out[1]);
  char line[64] = {};
  FILE* f = ::fdopen(out[0], "r");
  ASSERT_NE(std::fgets(line, sizeof line, f), nullptr) << "worker peer did not start";
  EXPECT_STREQ(line, "joined 3\n");
  for (int i = 0; i < 100 && service.stats().envs_assigned != 3; ++i) std::this_thread::sleep_for(10ms);
  ASSERT_EQ(service.stats().envs_assigned, 3u);

  const auto t0 = Clock::now();
  ::kill(pid, SIGKILL);
  ::waitpid(pid, nullptr, 0);
  while (service.stats().envs_free != 4 && Clock::now() - t0 < 5s) std::this_thread::sleep_for(5ms);
  const double released_s = std::chrono::duration<double>(Clock::now() - t0).count();
  std::fclose(f);
  EXPECT_EQ(service.stats().envs_free, 4u);
  EXPECT_LT(released_s, 2.0) << "released after " << released_s << " s";
  std::printf("released %.3f s after SIGKILL\n", released_s);

  // A new worker gets them.
  dds::DdsConfig wc;
  wc.domain_id = 113;
  WorkerClient next(wc);
  ASSERT_TRUE(next.wait_for_server(10s));
  EXPECT_EQ(next.join(4, 5s).size(), 4u);
}

}  // namespace
}  // namespace ans::service
