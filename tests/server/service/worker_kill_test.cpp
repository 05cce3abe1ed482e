// A worker process killed with SIGKILL: its environments go back to the pool within 2 s. Domain id 113. The test
// removes the killed worker's /dev/shm files afterwards.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <set>
#include <thread>

#include "server/service/dds_service.h"
#include "server/service/worker_client.h"
#include "tests/dds/shm_files.h"

namespace ans::service {
namespace {
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

TEST(WorkerKill, EnvironmentsReleasedWithinTwoSeconds) {
  ServiceConfig c;
  c.dds.domain_id = 113;
  c.pool = EnvPoolConfig{4, {"s"}};
  auto service = std::make_unique<DdsService>(c, nullptr);
  service->start();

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
  for (int i = 0; i < 100 && service->stats().envs_assigned != 3; ++i) std::this_thread::sleep_for(10ms);
  ASSERT_EQ(service->stats().envs_assigned, 3u);

  const std::set<std::string> worker_shm = test::shm_files_of(pid);
  const auto t0 = Clock::now();
  ::kill(pid, SIGKILL);
  ::waitpid(pid, nullptr, 0);
  while (service->stats().envs_free != 4 && Clock::now() - t0 < 5s) std::this_thread::sleep_for(5ms);
  const double released_s = std::chrono::duration<double>(Clock::now() - t0).count();
  std::fclose(f);
  EXPECT_EQ(service->stats().envs_free, 4u);
  EXPECT_LT(released_s, 2.0) << "released after " << released_s << " s";
  std::printf("released %.3f s after SIGKILL\n", released_s);

  // A new worker gets them.
  dds::DdsConfig wc;
  wc.domain_id = 113;
  {
    WorkerClient next(wc);
    ASSERT_TRUE(next.wait_for_server(10s));
    EXPECT_EQ(next.join(4, 5s).size(), 4u);
  }

  // SIGKILL left the worker's SHM segment and data-sharing pools behind, and the server keeps the pools mapped
  // while it lives. Once it is gone, remove them (users: `fastdds shm clean` + the cleanup in docs/DDS.md).
  service.reset();
  EXPECT_FALSE(worker_shm.empty());
  // Port segments (fastrtps_port*) are shared by every participant listening or sending there: they stay while
  // the server lives. The worker's own segment and data-sharing pools must go.
  std::set<std::string> own;
  for (const std::string& name : worker_shm) {
    if (name.rfind("fastrtps_port", 0) != 0) own.insert(name);
  }
  EXPECT_FALSE(own.empty());
  EXPECT_EQ(test::remove_orphaned_shm_files(own, 2s), 0) << "some of the killed worker's /dev/shm files stay in use";
}

}  // namespace
}  // namespace ans::service
