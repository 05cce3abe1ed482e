// `ans agent` killed with SIGKILL mid-episode (domain 151): the server takes its environments back within 2 s, the
// other worker keeps stepping undisturbed, and a new worker gets the freed environments and can step them.
#include <gtest/gtest.h>
#include <signal.h>

#include <chrono>
#include <memory>
#include <thread>

#include "common/error.h"
#include "idl/step.h"
#include "server/service/worker_client.h"
#include "tests/dds/shm_files.h"
#include "tests/eval/processes.h"

namespace ans {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

TEST(WorkerKill, EnvsComeBackWithinTwoSecondsAndTheOtherWorkerGoesOn) {
  test::TempDir tmp("ans-worker-kill");
  const std::filesystem::path split = test::make_split(ANS_BIN, tmp.path, 1);
  ASSERT_FALSE(split.empty());
  const std::string domain = "151";
  test::ChildProcess server({ANS_BIN, "--log-level", "warn", "server", "--scenes", split.string(), "--envs", "4",
                             "--domain", domain, "--threads", "1"});
  ASSERT_NE(test::line_starting(server, "server "), "");
  test::ChildProcess victim({ANS_BIN, "--log-level", "warn", "agent", "--policy", "random", "--envs", "2",
                             "--steps", "500", "--map-size", "240", "--domain", domain, "--threads", "1"});
  test::ChildProcess other({ANS_BIN, "--log-level", "warn", "agent", "--policy", "random", "--envs", "2", "--steps",
                            "40", "--map-size", "240", "--domain", domain, "--threads", "1"});
  ASSERT_NE(test::line_starting(victim, "agent "), "");
  ASSERT_NE(test::line_starting(other, "agent "), "");

  // The pool is full: a newcomer is refused until the victim's environments come back.
  dds::DdsConfig c;
  c.domain_id = 151;
  auto client = std::make_unique<service::WorkerClient>(c);
  service::WorkerClient& newcomer = *client;
  ASSERT_TRUE(newcomer.wait_for_server(10s));
  EXPECT_THROW(newcomer.join(2, 5s), Error);

  // Mid-episode (500-step episodes), but past the first second: a writer's AUTOMATIC liveliness counts only once
  // its first assertion arrived; a worker killed before that is noticed by the 3 s participant lease instead.
  std::this_thread::sleep_for(1500ms);
  const std::set<std::string> victim_shm = test::shm_files_of(victim.pid());
  const auto t0 = Clock::now();
  EXPECT_EQ(victim.stop(SIGKILL), 128 + SIGKILL);
  std::vector<service::EnvId> got;
  while (got.empty() && Clock::now() - t0 < 5s) {
    try {
      got = newcomer.join(2, 2s);
    } catch (const Error&) {
      std::this_thread::sleep_for(20ms);
    }
  }
  const double seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  ASSERT_EQ(got.size(), 2u);
  EXPECT_LT(seconds, 2.0) << "the newcomer got the environments " << seconds << " s after SIGKILL";
  std::printf("environments back %.3f s after SIGKILL\n", seconds);

  msg::ObservationBatch batch;
  ASSERT_FALSE(newcomer.reset(got, "", 7, batch, 5s).has_value());
  ASSERT_EQ(batch.envs().size(), 2u);
  EXPECT_TRUE(batch.envs()[0].reset());
  ASSERT_FALSE(newcomer.step(got, std::vector<std::uint8_t>{0, 1}, batch, 5s).has_value());
  EXPECT_EQ(batch.envs()[1].step(), 1u);
  newcomer.goodbye();
  client.reset();  // it maps the victim's SHM segment too

  // The other worker was never interrupted: it still runs and leaves cleanly (a failed request would end it with 1).
  std::this_thread::sleep_for(300ms);
  EXPECT_EQ(other.stop(SIGINT), 0);
  const std::string summary = test::line_starting(other, "agent ");
  EXPECT_NE(summary.find("episodes"), std::string::npos) << summary;
  EXPECT_EQ(server.stop(SIGTERM), 0);
  EXPECT_EQ(test::remove_orphaned_shm_files(victim_shm, 5s), 0);
}

}  // namespace
}  // namespace ans
