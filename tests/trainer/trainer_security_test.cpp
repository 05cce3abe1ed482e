// The trainer's traffic under DDS Security with scripts/make-certs.sh certificates (domain 159): a learning worker
// (identity "worker") publishes rollouts that the trainer (identity "trainer") reads, and reads the weights the
// trainer publishes; an eval client's identity, which may not feed the trainer, gets no sample through.
#include <gtest/gtest.h>

#include <chrono>
#include <condition_variable>
#include <cstdlib>
#include <mutex>
#include <thread>

#include "agent/worker/trainer_link.h"
#include "common/error.h"
#include "dds/participant.h"
#include "tests/eval/processes.h"
#include "tests/trainer/blob.h"
#include "tests/trainer/samples.h"
#include "trainer/service/intake.h"
#include "trainer/service/weights_publisher.h"

namespace ans {
namespace {
using namespace std::chrono_literals;

dds::DdsConfig secured(const std::string& certs, const std::string& identity) {
  dds::DdsConfig c;
  c.domain_id = 159;
  c.security.dir = certs;
  c.security.identity = identity;
  c.transport.shm = false;
  c.transport.data_sharing = false;
  return c;
}

// Steps received by the intake within `timeout`.
std::size_t steps_within(trainer::SampleIntake& intake, std::size_t want, std::chrono::milliseconds timeout) {
  std::vector<trainer::FromWorker<learned::StepSample>> steps;
  std::vector<trainer::FromWorker<learned::GlobalSample>> globals;
  std::vector<trainer::FromWorker<learned::EpisodeSummary>> episodes;
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (steps.size() < want && std::chrono::steady_clock::now() < deadline) {
    intake.wait(50ms);
    intake.drain(steps, globals, episodes);
  }
  return steps.size();
}

TEST(TrainerSecurity, CertifiedWorkerAndTrainerExchangeSamplesAndWeights) {
  if (std::system("command -v openssl > /dev/null") != 0) GTEST_SKIP() << "openssl not installed";
  test::TempDir tmp("ans-trainer-security");
  const std::string certs = (tmp.path / "pki").string();
  ASSERT_EQ(std::system((std::string(ANS_SOURCE_DIR) + "/scripts/make-certs.sh '" + certs + "' > /dev/null").c_str()),
            0);

  dds::Participant trainer_participant(secured(certs, "trainer"));
  trainer::SampleIntake intake(trainer_participant, {});
  trainer::WeightsPublisher weights(trainer_participant);

  // Negative control first: the eval identity may not publish rollouts, so nothing it sends arrives.
  {
    std::unique_ptr<worker::TrainerLink> intruder;
    try {
      intruder = std::make_unique<worker::TrainerLink>(secured(certs, "eval"));
    } catch (const Error&) {
      // Refused at writer creation by the access control plugin: as good as never delivered.
    }
    if (intruder) {
      std::this_thread::sleep_for(1500ms);  // time for a (denied) match
      for (int k = 0; k < 3; ++k) intruder->publish_steps(std::vector<learned::StepSample>{test::step_sample(0, 9, k)});
      EXPECT_EQ(steps_within(intake, 1, 1500ms), 0u) << "an eval identity fed the trainer";
      EXPECT_FALSE(intruder->trainer_present());
    }
  }

  worker::TrainerLink link(secured(certs, "worker"));
  std::mutex m;
  std::condition_variable cv;
  std::string got;
  link.on_weights([&](const std::string& model, std::uint64_t version, std::string bytes) {
    std::lock_guard lock(m);
    if (model == "slam" && version == 1) got = std::move(bytes);
    cv.notify_all();
  });
  const auto deadline = std::chrono::steady_clock::now() + 15s;
  while (!link.trainer_present() && std::chrono::steady_clock::now() < deadline) std::this_thread::sleep_for(20ms);
  ASSERT_TRUE(link.trainer_present()) << "the certified worker never matched the trainer's readers";

  for (int k = 0; k < 4; ++k) ASSERT_TRUE(link.publish_steps(std::vector<learned::StepSample>{test::step_sample(0, 1, k)}));
  EXPECT_EQ(steps_within(intake, 4, 10s), 4u);

  while (weights.matched() == 0 && std::chrono::steady_clock::now() < deadline) std::this_thread::sleep_for(20ms);
  ASSERT_GT(weights.matched(), 0) << "the worker's weights reader never matched";
  ASSERT_TRUE(weights.publish("slam", 1, test::blob_for(1)));
  std::unique_lock lock(m);
  ASSERT_TRUE(cv.wait_for(lock, 10s, [&] { return !got.empty(); })) << "weights did not reach the certified worker";
  EXPECT_EQ(got, test::blob_for(1));
}

}  // namespace
}  // namespace ans
