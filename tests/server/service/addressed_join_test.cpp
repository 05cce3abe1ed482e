// Several servers on one domain (domains 190, 183, 184 and 216, one per test: ctest runs them at once; docs/DDS.md "Several
// servers"): a join is addressed to one server and
// only that one assigns; steps go to it alone; the others ignore the traffic (no error replies to another server's
// worker); a worker that asks for more than any server has free gets a clear error naming each server.
#include <gtest/gtest.h>

#include <memory>
#include <thread>

#include "common/error.h"
#include "idl/control.h"
#include "idl/step.h"
#include "server/service/dds_service.h"
#include "server/service/worker_client.h"
#include "tests/server/service/fixtures.h"

namespace ans::service {
namespace {
using namespace std::chrono_literals;

// Stamps each observation with its env id.
class StampingSeam : public SimulatorSeam {
 public:
  void reset(EnvId, const std::string&, std::uint64_t) override {}
  void observe(std::span<const EnvId> envs, bool, msg::ObservationBatch& out) override {
    for (EnvId e : envs) out.envs().push_back(make(e));
  }
  void step(std::span<const EnvId> envs, std::span<const std::uint8_t>, bool, msg::ObservationBatch& out) override {
    for (EnvId e : envs) out.envs().push_back(make(e));
  }

 private:
  static msg::EnvObservation make(EnvId e) {
    msg::EnvObservation o;
    o.env_id(e);
    return o;
  }
};

ServiceConfig named(const std::string& name, std::size_t envs, int domain = 190) {
  ServiceConfig c;
  c.name = name;
  c.dds.domain_id = domain;
  c.dds.participant_name = name;
  c.pool = EnvPoolConfig{envs, {"scene_a"}};
  c.sessions.max_envs_per_worker = 4;
  return c;
}

// Waits until the client has seen the status of `n` servers.
bool sees_servers(WorkerClient& w, std::size_t n) {
  for (int i = 0; i < 500; ++i) {
    if (w.servers().size() >= n) return true;
    std::this_thread::sleep_for(10ms);
  }
  return false;
}

template <typename F>
bool eventually(F&& f) {
  for (int i = 0; i < 300; ++i) {
    if (f()) return true;
    std::this_thread::sleep_for(10ms);
  }
  return f();
}

TEST(AddressedJoin, OnlyTheAddressedServerAssignsAndServes) {
  StampingSeam seam_a, seam_b;
  DdsService a(named("srv_a", 2), &seam_a);
  DdsService b(named("srv_b", 3), &seam_b);
  a.start();
  b.start();
  WorkerClient w1(fixtures::worker_config(190));
  WorkerClient w2(fixtures::worker_config(190));
  WorkerClient w3(fixtures::worker_config(190));
  for (WorkerClient* w : {&w1, &w2, &w3}) {
    ASSERT_TRUE(w->wait_for_server(10s));
    ASSERT_TRUE(sees_servers(*w, 2));
  }
  // By default the one with the most free envs: b (3 free) for w1's 3.
  const std::vector<EnvId> e1 = w1.join(3, 5s);
  EXPECT_EQ(w1.server(), "srv_b");
  ASSERT_EQ(e1.size(), 3u);
  // By name: w2 asks for srv_a.
  w2.set_choice({"srv_a", {}});
  const std::vector<EnvId> e2 = w2.join(2, 5s);
  EXPECT_EQ(w2.server(), "srv_a");
  ASSERT_EQ(e2.size(), 2u);
  EXPECT_TRUE(eventually([&] { return a.stats().envs_assigned == 2 && b.stats().envs_assigned == 3; }))
      << "a " << a.stats().envs_assigned << ", b " << b.stats().envs_assigned;

  // Steps go to the joined server only; the other ignores them, without an error reply.
  msg::ObservationBatch batch;
  for (int i = 0; i < 5; ++i) {
    ASSERT_EQ(w1.step(e1, std::vector<std::uint8_t>{0, 1, 2}, batch, 5s), std::nullopt);
    ASSERT_EQ(batch.envs().size(), 3u);
    ASSERT_EQ(w2.step(e2, std::vector<std::uint8_t>{0, 0}, batch, 5s), std::nullopt);
    ASSERT_EQ(batch.envs().size(), 2u);
  }
  EXPECT_TRUE(eventually([&] { return a.stats().steps == 10 && b.stats().steps == 15; }))
      << "a " << a.stats().steps << ", b " << b.stats().steps;
  EXPECT_EQ(a.stats().rejections, 0u);
  EXPECT_EQ(b.stats().rejections, 0u);
  EXPECT_GT(a.stats().addressed_elsewhere, 0u);
  EXPECT_GT(b.stats().addressed_elsewhere, 0u);

  // Nobody has 2 free envs now: one clear error naming both, and nothing assigned anywhere.
  try {
    w3.join(2, 3s);
    ADD_FAILURE() << "a join for more than any server has free succeeded";
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("srv_a"), std::string::npos) << what;
    EXPECT_NE(what.find("srv_b"), std::string::npos) << what;
  }
  EXPECT_EQ(a.stats().envs_assigned + b.stats().envs_assigned, 5u);
  EXPECT_EQ(a.stats().workers + b.stats().workers, 2u);
}

// A planned shutdown (drain, what SIGTERM does) tells the joined worker at once; it rejoins the other server.
TEST(AddressedJoin, ADrainingServerHandsItsWorkerOffToAnother) {
  StampingSeam seam_a, seam_b;
  auto a = std::make_unique<DdsService>(named("srv_a", 2, 183), &seam_a);
  DdsService b(named("srv_b", 2, 183), &seam_b);
  a->start();
  b.start();
  WorkerClient w(fixtures::worker_config(183));
  ASSERT_TRUE(w.wait_for_server(10s));
  ASSERT_TRUE(sees_servers(w, 2));
  w.set_choice({"srv_a", {}});
  std::vector<EnvId> envs = w.join(2, 5s);
  w.set_choice({});
  msg::ObservationBatch batch;
  ASSERT_EQ(w.step(envs, std::vector<std::uint8_t>{0, 0}, batch, 5s), std::nullopt);

  const auto t0 = std::chrono::steady_clock::now();
  std::thread drain([&] { a->drain(1500ms); });
  bool lost = false;
  for (int i = 0; i < 200 && !lost; ++i) {
    try {
      w.step(envs, std::vector<std::uint8_t>{0, 0}, batch, 5s);
    } catch (const ServerLost& e) {
      lost = true;
      EXPECT_NE(std::string(e.what()).find("srv_a"), std::string::npos) << e.what();
    }
  }
  ASSERT_TRUE(lost);
  envs = w.rejoin(2, {});
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  drain.join();
  EXPECT_EQ(w.server(), "srv_b");
  ASSERT_EQ(envs.size(), 2u);
  EXPECT_LT(seconds, 2.0) << "handed off after " << seconds << " s";
  std::printf("handed off %.3f s after the drain began\n", seconds);
  EXPECT_TRUE(a->stats().draining);
  EXPECT_EQ(a->stats().envs_assigned, 0u);
  ASSERT_EQ(w.step(envs, std::vector<std::uint8_t>{1, 2}, batch, 5s), std::nullopt);
  EXPECT_EQ(batch.envs().size(), 2u);
  a.reset();
}

// A worker is granted envs by a server it is not asking (here: a JOIN addressed to any server in a domain of two,
// which both grant; in a cluster: a join it gave up on after no answer came in time, granted late). It gives them
// back when the grant arrives: no server keeps envs for a worker that is elsewhere (issue 30: such leaks filled a
// server, and a moved worker found no room).
TEST(AddressedJoin, AGrantFromAServerTheWorkerIsNotOnIsGivenBack) {
  StampingSeam seam_a, seam_b;
  DdsService a(named("srv_a", 2, 216), &seam_a);
  DdsService b(named("srv_b", 2, 216), &seam_b);
  a.start();
  b.start();
  // The setting: both servers granted one JOIN. Not always so: a server whose control reader had not yet matched
  // the worker's writer drops the JOIN (VOLATILE), and the worker stops re-sending once the first one answers. Then
  // that worker leaves and a new one tries (up to 5 times); what is tested comes after.
  std::unique_ptr<WorkerClient> w;
  std::vector<EnvId> envs;
  std::string mine;
  DdsService* other = nullptr;
  for (int attempt = 0; attempt < 5 && other == nullptr; ++attempt) {
    w = std::make_unique<WorkerClient>(fixtures::worker_config(216));
    ASSERT_TRUE(w->wait_for_server(10s));
    ASSERT_TRUE(sees_servers(*w, 2));
    envs = w->send_join(w->next_request_id(), 1, 5s);  // addressed to "": both may grant it
    ASSERT_EQ(envs.size(), 1u);
    mine = w->server();
    ASSERT_TRUE(mine == "srv_a" || mine == "srv_b") << mine;
    DdsService& candidate = mine == "srv_a" ? b : a;
    // It grants once the worker's readers have matched its writers (up to 2.5 s, longer on a loaded machine).
    for (int i = 0; i < 500 && other == nullptr; ++i) {
      if (candidate.stats().envs_assigned == 1) other = &candidate;
      else std::this_thread::sleep_for(10ms);
    }
    if (other == nullptr) {
      w.reset();  // its goodbye frees its own server's env
      ASSERT_TRUE(eventually([&] { return a.stats().envs_assigned + b.stats().envs_assigned == 0; }));
    }
  }
  ASSERT_NE(other, nullptr) << "in 5 tries, the other server never got the JOIN";
  // The other's ASSIGN reaches the worker while it steps on its own server: it says goodbye there.
  msg::ObservationBatch batch;
  bool given_back = false;
  for (int i = 0; i < 300 && !given_back; ++i) {
    ASSERT_EQ(w->step(envs, std::vector<std::uint8_t>{1}, batch, 5s), std::nullopt);
    given_back = other->stats().envs_assigned == 0 && other->stats().workers == 0;
    std::this_thread::sleep_for(10ms);
  }
  EXPECT_TRUE(given_back) << "the other server still holds " << other->stats().envs_assigned << " envs";
  DdsService& own = mine == "srv_a" ? a : b;
  EXPECT_EQ(own.stats().envs_assigned, 1u);
  EXPECT_EQ(w->server(), mine);
}

// Each server's status names its camera (workers project depth with it) and every scene it serves, also past the
// 64 an earlier status cut the list at (Gibson train has 72 scenes, HM3D train 800); more than the wire carries
// is refused when the service is configured.
TEST(AddressedJoin, EachStatusCarriesItsCameraAndEveryScene) {
  StampingSeam seam_a, seam_b;
  ServiceConfig ca = named("cam_a", 2, 184), cb = named("cam_b", 2, 184);
  ca.camera_height_m = 0.6;
  ca.camera_hfov_deg = 70.0;
  cb.pool.scenes.clear();
  for (int i = 0; i < 100; ++i) cb.pool.scenes.push_back("gibson_train_" + std::to_string(i));
  DdsService a(ca, &seam_a);
  DdsService b(cb, &seam_b);
  a.start();
  b.start();
  WorkerClient w(fixtures::worker_config(184));
  ASSERT_TRUE(sees_servers(w, 2));
  for (const ServerInfo& s : w.servers()) {
    if (s.name == "cam_a") {
      EXPECT_FLOAT_EQ(static_cast<float>(s.camera_height_m), 0.6f);
      EXPECT_FLOAT_EQ(static_cast<float>(s.camera_hfov_deg), 70.0f);
      EXPECT_EQ(s.scenes, std::vector<std::string>{"scene_a"});
    } else {
      EXPECT_FLOAT_EQ(static_cast<float>(s.camera_height_m), 1.25f);
      EXPECT_FLOAT_EQ(static_cast<float>(s.camera_hfov_deg), 90.0f);
      ASSERT_EQ(s.scenes.size(), 100u);
      EXPECT_EQ(s.scenes.back(), "gibson_train_99");
    }
  }
  ServiceConfig too_many = named("big", 1, 184);
  too_many.pool.scenes.assign(msg::kMaxStatusScenes + 1, "s");
  EXPECT_THROW(too_many.validate(), Error);
  ServiceConfig long_id = named("long", 1, 184);
  long_id.pool.scenes = {std::string(msg::kSceneIdChars + 1, 'x')};
  EXPECT_THROW(long_id.validate(), Error);
}

}  // namespace
}  // namespace ans::service
