// A stopped worker does not block the others with the server's shared-memory transport on (domain 171): an
// `ans agent` on `ans server --transport shm` is stopped with SIGSTOP mid-run; this process, a second worker,
// keeps stepping at least at half its earlier rate and without a long gap, both while the stopped one still counts
// as alive and after its lease ran out. (Before the observation writer filtered per worker, the stopped worker's
// SHM port filled with everybody's batches and the server's writes waited on it: docs/DDS.md, Transports.)
#include <gtest/gtest.h>
#include <signal.h>

#include <algorithm>
#include <chrono>
#include <cstdio>

#include "idl/step.h"
#include "server/service/worker_client.h"
#include "tests/eval/processes.h"

namespace ans {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

struct Window {
  int steps = 0;
  double max_gap_s = 0;
};

// Steps `envs` back to back for `length`, turning in place (episodes do not end).
Window step_for(service::WorkerClient& client, const std::vector<service::EnvId>& envs, Clock::duration length) {
  Window w;
  msg::ObservationBatch batch;
  const std::vector<std::uint8_t> turn(envs.size(), 1);
  const auto end = Clock::now() + length;
  for (auto last = Clock::now(); last < end;) {
    const auto rejected = client.step(envs, turn, batch, 3s);
    EXPECT_FALSE(rejected.has_value()) << "step rejected";
    if (rejected) break;
    const auto now = Clock::now();
    w.max_gap_s = std::max(w.max_gap_s, std::chrono::duration<double>(now - last).count());
    last = now;
    ++w.steps;
  }
  return w;
}

// Disabled: a known stall (docs/DDS.md, Transports): with SHM the server's writes can still wait on a stopped
// worker's references into the server's shared segment; the UDP default passes tests/agent/worker/slow_worker_test.
// Run it with --gtest_also_run_disabled_tests when working on the SHM path.
TEST(ShmSlowWorker, DISABLED_AStoppedWorkerDoesNotBlockTheOthers) {
  test::TempDir tmp("ans-shm-slow-worker");
  const std::filesystem::path split = test::make_split(ANS_BIN, tmp.path, 1);
  ASSERT_FALSE(split.empty());
  const std::string domain = "171";
  test::ChildProcess server({ANS_BIN, "--log-level", "warn", "server", "--scenes", split.string(), "--envs", "4",
                             "--domain", domain, "--threads", "1", "--max-steps", "100000", "--transport", "shm"});
  const std::string ready = test::line_starting(server, "server ");
  ASSERT_NE(ready.find("shm to workers"), std::string::npos) << ready;
  test::ChildProcess slow({ANS_BIN, "--log-level", "warn", "agent", "--policy", "random", "--envs", "2", "--steps",
                           "100000", "--map-size", "240", "--domain", domain, "--threads", "1"});
  ASSERT_NE(test::line_starting(slow, "agent "), "");

  dds::DdsConfig c;
  c.domain_id = 171;  // SHM on (the default): local traffic to this worker goes through shared memory
  service::WorkerClient client(c);
  ASSERT_TRUE(client.wait_for_server(10s));
  const std::vector<service::EnvId> envs = client.join(2, 5s);
  ASSERT_EQ(envs.size(), 2u);
  msg::ObservationBatch batch;
  ASSERT_FALSE(client.reset(envs, "", 3, batch, 5s).has_value());

  const Window before = step_for(client, envs, 1s);
  ASSERT_GT(before.steps, 0);
  ASSERT_EQ(::kill(slow.pid(), SIGSTOP), 0);
  const Window stopped = step_for(client, envs, 1s);   // still alive to the server (lease 1.5 s)
  const Window released = step_for(client, envs, 1s);  // its lease ran out meanwhile
  ::kill(slow.pid(), SIGCONT);
  std::printf("steps/s of the other worker: %d before, %d while stopped, %d after; max gaps %.3f %.3f %.3f s\n",
              before.steps, stopped.steps, released.steps, before.max_gap_s, stopped.max_gap_s, released.max_gap_s);

  EXPECT_GE(2 * stopped.steps, before.steps);
  EXPECT_GE(2 * released.steps, before.steps);
  EXPECT_LT(stopped.max_gap_s, 0.5);
  EXPECT_LT(released.max_gap_s, 0.5);

  client.goodbye();
  slow.stop(SIGTERM);  // released while it slept: it may end with an error, not hang
  EXPECT_EQ(server.stop(SIGTERM), 0);
}

}  // namespace
}  // namespace ans
