// A slow worker never blocks the others (domain 154; 171 for the SHM case): an `ans agent` is stopped with SIGSTOP mid-run, so its
// pending observations, acknowledgements and liveliness go unanswered; a second worker (this process) keeps
// stepping at least at half its rate from before the stall, with no long gap, both while the stalled worker still
// counts as alive (first second) and after its lease ran out and its environments went back.
#include <gtest/gtest.h>
#include <signal.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <string>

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

// Steps `envs` back to back for `length`; turning in place keeps episodes from ending.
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

// Server on `domain` with `transport` (udp|shm); this process's client uses the library default (SHM on), so with
// --transport shm its traffic with the server goes through shared memory.
void expect_stalled_worker_does_not_slow_others(int domain_id, const std::string& transport) {
  test::TempDir tmp("ans-slow-worker-" + transport);
  const std::filesystem::path split = test::make_split(ANS_BIN, tmp.path, 1);
  ASSERT_FALSE(split.empty());
  const std::string domain = std::to_string(domain_id);
  test::ChildProcess server({ANS_BIN, "--log-level", "warn", "server", "--scenes", split.string(), "--envs", "4",
                             "--domain", domain, "--threads", "1", "--max-steps", "100000", "--transport", transport});
  ASSERT_NE(test::line_starting(server, "server "), "");
  test::ChildProcess slow({ANS_BIN, "--log-level", "warn", "agent", "--policy", "random", "--envs", "2", "--steps",
                           "100000", "--map-size", "240", "--domain", domain, "--threads", "1"});
  ASSERT_NE(test::line_starting(slow, "agent "), "");

  dds::DdsConfig c;
  c.domain_id = domain_id;
  service::WorkerClient client(c);
  ASSERT_TRUE(client.wait_for_server(10s));
  const std::vector<service::EnvId> envs = client.join(2, 5s);
  ASSERT_EQ(envs.size(), 2u);
  msg::ObservationBatch batch;
  ASSERT_FALSE(client.reset(envs, "", 3, batch, 5s).has_value());

  const Window before = step_for(client, envs, 1s);  // both workers stepping
  ASSERT_GT(before.steps, 0);
  ASSERT_EQ(::kill(slow.pid(), SIGSTOP), 0);
  const Window stalled = step_for(client, envs, 1s);    // the stalled one is still alive to the server
  const Window released = step_for(client, envs, 1s);   // its lease (1.5 s) ran out meanwhile
  ::kill(slow.pid(), SIGCONT);
  std::printf("%s: steps/s of the other worker: %d before, %d while stalled, %d after; max gaps %.3f %.3f %.3f s\n",
              transport.c_str(), before.steps, stalled.steps, released.steps, before.max_gap_s, stalled.max_gap_s,
              released.max_gap_s);

  EXPECT_GE(2 * stalled.steps, before.steps);
  EXPECT_GE(2 * released.steps, before.steps);
  EXPECT_LT(stalled.max_gap_s, 0.5);
  EXPECT_LT(released.max_gap_s, 0.5);

  client.goodbye();
  slow.stop(SIGTERM);  // its environments were released while it slept: it may end with an error, not hang
  EXPECT_EQ(server.stop(SIGTERM), 0);
}

TEST(SlowWorker, AStalledWorkerDoesNotSlowTheOthers) { expect_stalled_worker_does_not_slow_others(154, "udp"); }

// Disabled: a known, rare stall of the opt-in SHM server (docs/DDS.md, Transports): a worker stopped inside a
// data-sharing notification lock can cost the others two 1 s lock timeouts (seen 2 of ~58 runs with batches through
// the SHM segment, 0 of 46 with the current profiles). Run it with --gtest_also_run_disabled_tests when working on
// the SHM path.
TEST(SlowWorker, DISABLED_AStalledWorkerDoesNotSlowTheOthersOverShm) {
  expect_stalled_worker_does_not_slow_others(171, "shm");
}

}  // namespace
}  // namespace ans
