// The service steps the step requests of several workers that are queued together in one simulator call
// (SimulatorSeam::step_coalesced). Domain ids 175-176 (docs/DDS.md).
#include <gtest/gtest.h>

#include <atomic>
#include <map>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

#include "common/error.h"
#include "idl/step.h"
#include "server/service/dds_service.h"
#include "server/service/worker_client.h"
#include "tests/server/service/fixtures.h"

namespace ans::service {
namespace {
using fixtures::worker_config;
using namespace std::chrono_literals;

// Stamps each observation with its env id, step count and action; takes `delay` per simulator call so requests
// queue up behind it; records how many requests each call served.
class SlowSeam : public SimulatorSeam {
 public:
  void reset(EnvId env, const std::string&, std::uint64_t) override { steps_[env] = 0; }
  void observe(std::span<const EnvId> envs, bool, msg::ObservationBatch& out) override {
    for (EnvId e : envs) {
      out.envs().emplace_back();
      out.envs().back().env_id(e);
    }
  }
  void step(std::span<const EnvId> envs, std::span<const std::uint8_t> actions, bool,
            msg::ObservationBatch& out) override {
    const StepSlice one{envs, actions, false, &out};
    step_coalesced(std::span<const StepSlice>(&one, 1));
  }
  bool step_coalesced(std::span<const StepSlice> slices) override {
    entered.store(true);
    std::this_thread::sleep_for(std::chrono::milliseconds(delay_ms.load()));
    {
      std::lock_guard lock(mutex);
      round_sizes.push_back(slices.size());
    }
    for (const StepSlice& s : slices) {
      for (std::size_t i = 0; i < s.env_ids.size(); ++i) s.out->envs().push_back(make(s.env_ids[i], s.actions[i]));
    }
    return true;
  }
  std::atomic<int> delay_ms{0};
  std::atomic<bool> entered{false};
  std::mutex mutex;
  std::vector<std::size_t> round_sizes;

 private:
  msg::EnvObservation make(EnvId e, std::uint8_t action) {
    msg::EnvObservation o;
    o.env_id(e);
    o.step(++steps_[e]);
    o.rgb()[0] = static_cast<std::uint8_t>(e);
    o.rgb()[1] = action;
    return o;
  }
  std::map<EnvId, std::uint32_t> steps_;
};

ServiceConfig service_config(int domain, std::size_t envs) {
  ServiceConfig c;
  c.dds.domain_id = domain;
  c.dds.participant_name = "test-server";
  c.pool = EnvPoolConfig{envs, {"scene_a"}};
  c.sessions.max_envs_per_worker = 2;
  c.max_envs_per_round = 4;
  return c;
}

TEST(ServiceConfig, RoundCapMustFitOneRequest) {
  ServiceConfig c = service_config(175, 4);
  c.max_envs_per_round = 1;
  EXPECT_THROW(c.validate(), Error);
  c.max_envs_per_round = 2;
  c.coalesce_window = std::chrono::microseconds(-1);
  EXPECT_THROW(c.validate(), Error);
}

// While the simulator is busy with one worker's request, three others arrive: one is rejected on its own (not its
// environment), the other two are stepped together in one call and get their own, intact batches.
TEST(DdsServiceCoalescing, QueuedRequestsShareOneStepAndARejectionStaysWithItsRequest) {
  SlowSeam seam;
  DdsService service(service_config(175, 8), &seam);
  service.start();
  std::vector<std::unique_ptr<WorkerClient>> w;
  std::vector<std::vector<EnvId>> envs;
  for (int i = 0; i < 4; ++i) {
    w.push_back(std::make_unique<WorkerClient>(worker_config(175)));
    ASSERT_TRUE(w.back()->wait_for_server(10s));
    envs.push_back(w.back()->join(2, 5s));
    ASSERT_EQ(envs.back().size(), 2u);
  }
  seam.delay_ms.store(600);
  std::vector<msg::ObservationBatch> batches(4);
  std::vector<std::optional<Rejection>> answers(4);
  std::vector<std::thread> threads;
  threads.emplace_back([&] { answers[0] = w[0]->step(envs[0], std::vector<std::uint8_t>{1, 1}, batches[0], 10s); });
  for (int i = 0; i < 500 && !seam.entered.load(); ++i) std::this_thread::sleep_for(2ms);
  ASSERT_TRUE(seam.entered.load());
  threads.emplace_back([&] { answers[1] = w[1]->step(envs[1], std::vector<std::uint8_t>{2, 2}, batches[1], 10s); });
  threads.emplace_back([&] { answers[2] = w[2]->step(envs[2], std::vector<std::uint8_t>{1, 2}, batches[2], 10s); });
  // Worker 3 asks to step worker 1's environments: rejected, and only it.
  threads.emplace_back([&] { answers[3] = w[3]->step(envs[1], std::vector<std::uint8_t>{1, 1}, batches[3], 10s); });
  for (auto& t : threads) t.join();

  for (int i = 0; i < 3; ++i) {
    ASSERT_EQ(answers[i], std::nullopt) << "worker " << i << ": " << answers[i]->reason;
    EXPECT_EQ(batches[i].worker(), w[i]->id());
    ASSERT_EQ(batches[i].envs().size(), 2u);
    for (int k = 0; k < 2; ++k) {
      EXPECT_EQ(batches[i].envs()[k].env_id(), envs[i][k]);
      EXPECT_EQ(batches[i].envs()[k].step(), 1u);
    }
  }
  EXPECT_EQ(batches[2].envs()[1].rgb()[1], 2);
  ASSERT_TRUE(answers[3].has_value());
  EXPECT_EQ(answers[3]->code, RejectCode::kNotOwner);
  const ServiceStats st = service.stats();
  EXPECT_EQ(st.steps, 6u);
  EXPECT_EQ(st.rejections, 1u);
  EXPECT_EQ(st.step_rounds, 2u);
  EXPECT_EQ(st.coalesced_rounds, 1u);
  EXPECT_EQ(st.coalesced_requests, 2u);
  std::lock_guard lock(seam.mutex);
  EXPECT_EQ(seam.round_sizes, (std::vector<std::size_t>{1, 2}));
}

// A worker's second request never joins the round of its first (it would step the same envs twice in one call),
// and the round cap splits larger groups; with a window the server waits for the other workers' requests.
TEST(DdsServiceCoalescing, RoundsHoldOneRequestPerWorkerAndRespectTheCap) {
  SlowSeam seam;
  ServiceConfig config = service_config(176, 8);
  config.coalesce_window = std::chrono::microseconds(300000);
  DdsService service(config, &seam);
  service.start();
  std::vector<std::unique_ptr<WorkerClient>> w;
  std::vector<std::vector<EnvId>> envs;
  for (int i = 0; i < 3; ++i) {
    w.push_back(std::make_unique<WorkerClient>(worker_config(176)));
    ASSERT_TRUE(w.back()->wait_for_server(10s));
    envs.push_back(w.back()->join(2, 5s));
  }
  std::vector<std::thread> threads;
  std::atomic<int> failures{0};
  for (int i = 0; i < 3; ++i) {
    threads.emplace_back([&, i] {
      msg::ObservationBatch b;
      for (int k = 1; k <= 5; ++k) {
        if (w[i]->step(envs[i], std::vector<std::uint8_t>{1, 2}, b, 10s) || b.envs().size() != 2 ||
            b.envs()[0].step() != static_cast<std::uint32_t>(k) || b.envs()[1].env_id() != envs[i][1]) {
          ++failures;
        }
      }
    });
  }
  for (auto& t : threads) t.join();
  EXPECT_EQ(failures.load(), 0);
  const ServiceStats st = service.stats();
  EXPECT_EQ(st.steps, 30u);
  EXPECT_GT(st.coalesced_rounds, 0u);
  std::lock_guard lock(seam.mutex);
  for (std::size_t n : seam.round_sizes) EXPECT_LE(n, 2u);  // cap 4 envs = 2 requests of 2
}

}  // namespace
}  // namespace ans::service
