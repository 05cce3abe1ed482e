// The DDS adapter over real Fast DDS participants in one process. Domain ids 110-112, 174, 179, 180 (docs/DDS.md).
#include "server/service/dds_service.h"

#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <thread>

#include "common/error.h"
#include "dds/endpoint.h"
#include "dds/topics.h"
#include "idl/step.h"
#include "idl/stepPubSubTypes.h"
#include "server/service/worker_client.h"
#include "tests/dds/raw_type.h"
#include "tests/dds/shm_files.h"
#include "tests/server/service/fixtures.h"

namespace ans::service {
namespace {
using fixtures::worker_config;
using namespace std::chrono_literals;

// Test double of the simulator seam: the real simulator (issue 3) is not connected to the service yet. It stamps
// each observation with its env id and step count so the test can see the batch went through intact.
class RecordingSeam : public SimulatorSeam {
 public:
  void reset(EnvId env, const std::string&, std::uint64_t episode_id) override {
    steps_[env] = 0;
    episodes_[env] = episode_id;
  }
  void observe(std::span<const EnvId> envs, bool, msg::ObservationBatch& out) override {
    for (EnvId e : envs) out.envs().push_back(make(e, true));
  }
  void step(std::span<const EnvId> envs, std::span<const std::uint8_t> actions, bool, msg::ObservationBatch& out) override {
    for (std::size_t i = 0; i < envs.size(); ++i) {
      ++steps_[envs[i]];
      out.envs().push_back(make(envs[i], false));
      out.envs().back().rgb()[1] = actions[i];
    }
  }

 private:
  msg::EnvObservation make(EnvId e, bool reset) {
    msg::EnvObservation o;
    o.env_id(e);
    o.episode_id(episodes_[e]);
    o.step(steps_[e]);
    o.reset(reset);
    o.rgb()[0] = static_cast<std::uint8_t>(e);
    o.depth_mm()[16383] = 1234;
    return o;
  }
  std::map<EnvId, std::uint32_t> steps_;
  std::map<EnvId, std::uint64_t> episodes_;
};

ServiceConfig service_config(int domain, std::size_t envs) {
  ServiceConfig c;
  c.dds.domain_id = domain;
  c.dds.participant_name = "test-server";
  c.pool = EnvPoolConfig{envs, {"scene_a", "scene_b"}};
  c.sessions.max_envs_per_worker = 3;
  return c;
}

// The worker's environments once it has found the server and joined (none if it found no server).
std::vector<EnvId> join_when_found(WorkerClient& worker, std::size_t count) {
  if (!worker.wait_for_server(10s)) return {};
  return worker.join(count, 5s);
}

TEST(DdsService, JoinResetStepRoundTrip) {
  RecordingSeam seam;
  DdsService service(service_config(110, 4), &seam);
  service.start();
  WorkerClient worker(worker_config(110));
  const std::vector<EnvId> envs = join_when_found(worker, 2);
  EXPECT_EQ(envs, (std::vector<EnvId>{0, 1}));

  msg::ObservationBatch batch;
  ASSERT_EQ(worker.reset(envs, "scene_b", 77, batch, 5s), std::nullopt);
  ASSERT_EQ(batch.envs().size(), 2u);
  EXPECT_TRUE(batch.envs()[0].reset());
  EXPECT_EQ(batch.envs()[1].episode_id(), 77u);

  const std::vector<std::uint8_t> actions{msg::kActionTurnLeft, msg::kActionTurnRight};
  for (int i = 1; i <= 3; ++i) {
    ASSERT_EQ(worker.step(envs, actions, batch, 5s), std::nullopt);
    ASSERT_EQ(batch.envs().size(), 2u);
    EXPECT_EQ(batch.worker(), worker.id());
    EXPECT_EQ(batch.envs()[1].env_id(), 1u);
    EXPECT_EQ(batch.envs()[1].rgb()[0], 1);
    EXPECT_EQ(batch.envs()[1].rgb()[1], msg::kActionTurnRight);
    EXPECT_EQ(batch.envs()[0].step(), static_cast<std::uint32_t>(i));
    EXPECT_EQ(batch.envs()[0].depth_mm()[16383], 1234);
  }
  EXPECT_EQ(service.stats().steps, 6u);
  worker.goodbye();
  for (int i = 0; i < 100 && service.stats().envs_free != 4; ++i) std::this_thread::sleep_for(20ms);
  EXPECT_EQ(service.stats().envs_free, 4u);
}

TEST(DdsService, MalformedTrafficIsRejectedAndServingContinues) {
  RecordingSeam seam;
  DdsService service(service_config(111, 5), &seam);
  service.start();
  WorkerClient w1(worker_config(111));
  WorkerClient w2(worker_config(111));
  ASSERT_TRUE(w1.wait_for_server(10s));
  ASSERT_TRUE(w2.wait_for_server(10s));
  const std::vector<EnvId> mine = w1.join(2, 5s);   // 0, 1
  const std::vector<EnvId> other = w2.join(2, 5s);  // 2, 3
  msg::ObservationBatch batch;

  auto expect_code = [&](RejectCode code, std::vector<std::uint32_t> envs, std::vector<std::uint8_t> actions,
                         std::string claimed = "") {
    msg::StepRequest r;
    r.worker(claimed.empty() ? w1.id() : claimed);
    r.request_id(w1.next_request_id());
    r.seq(1000 + r.request_id());
    r.env_ids(envs);
    r.actions(actions);
    auto rej = w1.send_step(r, batch, 5s);
    ASSERT_TRUE(rej.has_value()) << "expected " << to_string(code);
    EXPECT_EQ(rej->code, code) << rej->reason;
    EXPECT_FALSE(rej->reason.empty());
  };
  expect_code(RejectCode::kUnknownEnv, {99}, {0});
  expect_code(RejectCode::kBadAction, {mine[0]}, {7});
  expect_code(RejectCode::kNotOwner, {other[0]}, {0});
  expect_code(RejectCode::kMalformed, {mine[0], mine[1]}, {0});          // truncated action list
  expect_code(RejectCode::kOversize, {0, 1, 2, 3}, {0, 0, 0, 0});        // over the 3-per-worker cap
  expect_code(RejectCode::kOversize, std::vector<std::uint32_t>(17, 0),  // over the IDL bound, still on the wire
              std::vector<std::uint8_t>(17, 0));
  expect_code(RejectCode::kNotOwner, {mine[0]}, {0}, w2.id());           // spoofing another worker's id
  EXPECT_GE(service.stats().rejections, 7u);

  // The server still serves both workers.
  ASSERT_EQ(w1.step(mine, std::vector<std::uint8_t>{0, 1}, batch, 5s), std::nullopt);
  EXPECT_EQ(batch.envs().size(), 2u);
  ASSERT_EQ(w2.step(other, std::vector<std::uint8_t>{2, 2}, batch, 5s), std::nullopt);
  EXPECT_EQ(batch.envs()[0].env_id(), other[0]);
}

// Samples the generated code cannot decode (a boolean of 7, a bad encapsulation header) are dropped where they
// arrive; before dds/checked_type.h the first one threw out of the server's take() and, left in the history, made
// every later take throw: the server stopped serving. A decodable request behind them from the same publisher is
// answered (with the rejection it deserves), and a joined worker keeps stepping.
TEST(DdsService, UndecodableSamplesAreDroppedAndServingContinues) {
  RecordingSeam seam;
  DdsService service(service_config(181, 4), &seam);
  service.start();
  WorkerClient worker(worker_config(181));
  const std::vector<EnvId> envs = join_when_found(worker, 2);
  ASSERT_EQ(envs.size(), 2u);
  dds::Participant raw_participant(worker_config(181));
  dds::Writer<test::RawType<msg::StepRequestPubSubType>> raw(raw_participant, dds::topics::kStepRequest, dds::profiles::kRequestWriter);
  ASSERT_TRUE(raw.wait_for_matched(1, 10s));
  msg::StepRequest valid;
  valid.worker(raw_participant.guid_prefix());
  valid.request_id(1);
  valid.seq(1);
  valid.env_ids({0});
  valid.actions({0});
  const test::RawSample ok = test::serialized<msg::StepRequestPubSubType>(valid);
  msg::StepRequest flipped = valid;
  flipped.want_supervision(true);
  const std::size_t bool_at = test::first_difference(ok, test::serialized<msg::StepRequestPubSubType>(flipped));
  ASSERT_LT(bool_at, ok.bytes.size());
  test::RawSample bad_bool = ok;
  bad_bool.bytes[bool_at] = 7;  // want_supervision: a boolean of 7
  test::RawSample bad_header = ok;
  bad_header.bytes[0] = 0x42;
  const std::uint64_t rejections = service.stats().rejections;
  ASSERT_TRUE(raw.write(bad_bool));
  ASSERT_TRUE(raw.write(bad_header));
  ASSERT_TRUE(raw.write(ok));  // not joined: rejected, which proves the server read past the bad ones
  for (int i = 0; i < 500 && service.stats().rejections == rejections; ++i) std::this_thread::sleep_for(10ms);
  EXPECT_EQ(service.stats().rejections, rejections + 1);
  msg::ObservationBatch batch;
  ASSERT_EQ(worker.reset(envs, "", 3, batch, 5s), std::nullopt);
  ASSERT_EQ(worker.step(envs, std::vector<std::uint8_t>{0, 1}, batch, 5s), std::nullopt);
  EXPECT_EQ(batch.envs().size(), 2u);
}

// A JOIN is idempotent by request id (the worker re-sends one that got no answer): the repeat gets the same
// environments and assigns nothing more; a new request id joins for more.
TEST(DdsService, ARepeatedJoinIsAnsweredWithTheSameEnvironments) {
  RecordingSeam seam;
  DdsService service(service_config(182, 6), &seam);
  service.start();
  WorkerClient worker(worker_config(182));
  ASSERT_TRUE(worker.wait_for_server(10s));
  const std::uint64_t rid = worker.next_request_id();
  const std::vector<EnvId> first = worker.send_join(rid, 2, 5s);
  ASSERT_EQ(first.size(), 2u);
  EXPECT_EQ(worker.send_join(rid, 2, 5s), first);
  for (int i = 0; i < 100 && service.stats().envs_assigned != 2; ++i) std::this_thread::sleep_for(10ms);
  EXPECT_EQ(service.stats().envs_assigned, 2u);
  const std::vector<EnvId> more = worker.join(1, 5s);
  ASSERT_EQ(more.size(), 1u);
  EXPECT_EQ(std::count(first.begin(), first.end(), more[0]), 0);
  for (int i = 0; i < 100 && service.stats().envs_assigned != 3; ++i) std::this_thread::sleep_for(10ms);
  EXPECT_EQ(service.stats().envs_assigned, 3u);
}

TEST(DdsService, WithoutSimulatorAnswersNotServing) {
  DdsService service(service_config(112, 2), nullptr);
  service.start();
  WorkerClient worker(worker_config(112));
  const std::vector<EnvId> envs = join_when_found(worker, 1);
  msg::ObservationBatch batch;
  auto rej = worker.step(envs, std::vector<std::uint8_t>{0}, batch, 5s);
  ASSERT_TRUE(rej.has_value());
  EXPECT_EQ(rej->code, RejectCode::kNotServing);
  EXPECT_THROW(worker.join(5, 5s), Error);  // over the per-worker cap: refused with the server's reason
}

// Each worker is answered on its own observation topic: the server has one writer per joined worker, each matched
// by exactly one reader (its worker's), so no worker's transport carries another's batches; goodbye removes it.
TEST(DdsService, EachWorkerIsSentOnlyItsOwnBatches) {
  RecordingSeam seam;
  DdsService service(service_config(174, 4), &seam);
  service.start();
  WorkerClient w1(worker_config(174));
  WorkerClient w2(worker_config(174));
  ASSERT_TRUE(w1.wait_for_server(10s));
  ASSERT_TRUE(w2.wait_for_server(10s));
  const std::vector<EnvId> e1 = w1.join(2, 5s);
  const std::vector<EnvId> e2 = w2.join(2, 5s);
  msg::ObservationBatch batch;
  for (int i = 0; i < 5; ++i) {
    ASSERT_EQ(w1.step(e1, std::vector<std::uint8_t>{0, 1}, batch, 5s), std::nullopt);
    EXPECT_EQ(batch.worker(), w1.id());
    ASSERT_EQ(w2.step(e2, std::vector<std::uint8_t>{2, 2}, batch, 5s), std::nullopt);
    EXPECT_EQ(batch.worker(), w2.id());
    EXPECT_EQ(batch.envs()[0].env_id(), e2[0]);
  }
  for (int i = 0; i < 100 && service.stats().steps != 20; ++i) std::this_thread::sleep_for(10ms);
  EXPECT_EQ(service.stats().observation_writers, 2u);
  EXPECT_EQ(service.stats().observation_readers, 2u);  // not 4: neither worker reads the other's
  w1.goodbye();
  for (int i = 0; i < 100 && service.stats().observation_writers != 1; ++i) std::this_thread::sleep_for(10ms);
  EXPECT_EQ(service.stats().observation_writers, 1u);
  ASSERT_EQ(w2.step(e2, std::vector<std::uint8_t>{0, 0}, batch, 5s), std::nullopt);
}

// Data-sharing pools of at least 1 MB this process maps: only an observation writer's (2 batches of ~1.3 MB).
int observation_pools_mapped() {
  int n = 0;
  for (const std::string& f : test::shm_files_of(getpid())) {
    std::error_code ec;
    if (f.rfind("fast_datasharing_", 0) == 0 && std::filesystem::file_size("/dev/shm/" + f, ec) >= (1u << 20)) ++n;
  }
  return n;
}

// Asked for (`--data-sharing`), the UDP-only server gives each worker's observation writer a data-sharing pool,
// unless data-sharing is off in its DDS config (`--no-shm`); by default none; the batches arrive intact either way.
TEST(DdsService, ObservationWriterSharesDataUnlessTurnedOff) {
  for (const int mode : {0, 1, 2}) {  // asked for; asked for but off in the DDS config; not asked for
    const bool data_sharing = mode == 0;
    RecordingSeam seam;
    ServiceConfig config = service_config(179, 4);
    config.observation_data_sharing = mode != 2;
    config.dds.transport.data_sharing = mode != 1;
    DdsService service(config, &seam);
    service.start();
    WorkerClient worker(worker_config(179));
    const std::vector<EnvId> envs = join_when_found(worker, 2);
    ASSERT_EQ(envs.size(), 2u);
    msg::ObservationBatch batch;
    for (std::uint8_t a = 0; a < 3; ++a) {
      ASSERT_EQ(worker.step(envs, std::vector<std::uint8_t>{a, a}, batch, 5s), std::nullopt);
      ASSERT_EQ(batch.envs().size(), 2u);
      EXPECT_EQ(batch.envs()[1].rgb()[1], a);
      EXPECT_EQ(batch.envs()[1].depth_mm()[16383], 1234);
    }
    EXPECT_EQ(observation_pools_mapped(), data_sharing ? 1 : 0) << "mode " << mode;
  }
}

// The diagnostics `ans bench dds` reports: the server's stage totals and the worker's per-step timestamps add up
// to what happened (a seam that takes 15 ms per step, 5 steps) and never exceed the round trips the worker saw.
TEST(DdsService, StageTotalsAndStepTimingAccountForEachStep) {
  class SleepySeam : public RecordingSeam {
   public:
    void step(std::span<const EnvId> envs, std::span<const std::uint8_t> actions, bool sup,
              msg::ObservationBatch& out) override {
      std::this_thread::sleep_for(15ms);
      RecordingSeam::step(envs, actions, sup, out);
    }
  } seam;
  DdsService service(service_config(180, 4), &seam);
  service.start();
  WorkerClient worker(worker_config(180));
  const std::vector<EnvId> envs = join_when_found(worker, 2);
  ASSERT_EQ(envs.size(), 2u);
  msg::ObservationBatch batch;
  constexpr int kSteps = 5;
  double round_trips_s = 0;
  for (int i = 0; i < kSteps; ++i) {
    ASSERT_EQ(worker.step(envs, std::vector<std::uint8_t>{1, 2}, batch, 5s), std::nullopt);
    const StepTiming& t = worker.last_step_timing();
    EXPECT_LE(t.request_write_s, t.request_sent_s);
    // From before the write: a worker preempted between write() and its clock read sees the answer sooner.
    EXPECT_GE(t.batch_source_s - t.request_write_s, 0.015) << "the answer was written before the step ended";
    EXPECT_LE(t.batch_source_s, t.batch_received_s);
    EXPECT_LE(t.batch_received_s, t.batch_taken_s);
    EXPECT_GE(batch.step_time_us(), 15000u);
    round_trips_s += t.batch_taken_s - t.request_write_s;
  }
  // The snapshot is refreshed at the service thread's next wake-up after the last publish.
  ServiceStats stats = service.stats();
  for (int i = 0; i < 200 && stats.stages.requests < kSteps; ++i, stats = service.stats())
    std::this_thread::sleep_for(10ms);
  const StageTotals& st = stats.stages;
  ASSERT_EQ(st.requests, static_cast<std::uint64_t>(kSteps));
  EXPECT_GE(st.step_us, kSteps * 15000.0);
  EXPECT_GE(st.request_transit_us, 0.0);
  EXPECT_GE(st.queued_us, 0.0);
  EXPECT_GE(st.publish_us, 0.0);
  // Transit, queueing and the step lie inside their request's round trip. Publishing overlaps its end: write()
  // hands the batch to the transport, which (data sharing) can wake the worker to take it before write() returns
  // to the server's clock, so it is bounded on its own (seen once beside a loaded suite: the four summed 218 us
  // over the 87 ms of round trips).
  EXPECT_LE(st.request_transit_us + st.queued_us + st.step_us, 1e6 * round_trips_s);
  EXPECT_LE(st.publish_us, 1e6 * round_trips_s);
  EXPECT_EQ(stats.step_rounds, static_cast<std::uint64_t>(kSteps));
}

}  // namespace
}  // namespace ans::service
