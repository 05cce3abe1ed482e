// DdsEnvs hands the agent stack the wire's RGB and, when asked for, the supervision (domain 166), and fails over to
// another server when its server is lost, the episodes cut off there run again (domain 191; docs/DDS.md).
#include "agent/worker/dds_envs.h"

#include <gtest/gtest.h>

#include <map>

#include "agent/policies/planner_policy.h"
#include "idl/step.h"
#include "server/service/dds_service.h"

namespace ans::worker {
namespace {
using namespace std::chrono_literals;

// A seam that stamps frames and fills supervision only when the request asks for it.
class SupervisingSeam final : public service::SimulatorSeam {
 public:
  void reset(service::EnvId env, const std::string&, std::uint64_t) override { steps_[env] = 0; }
  void observe(std::span<const service::EnvId> envs, bool sup, msg::ObservationBatch& out) override {
    for (service::EnvId e : envs) out.envs().push_back(make(e, sup));
  }
  void step(std::span<const service::EnvId> envs, std::span<const std::uint8_t>, bool sup,
            msg::ObservationBatch& out) override {
    for (service::EnvId e : envs) {
      ++steps_[e];
      out.envs().push_back(make(e, sup));
    }
  }

 private:
  msg::EnvObservation make(service::EnvId e, bool sup) {
    msg::EnvObservation o;
    o.env_id(e);
    o.step(steps_[e]);
    o.reset(steps_[e] == 0);
    o.rgb()[0] = static_cast<std::uint8_t>(10 + e);
    o.rgb()[49151] = static_cast<std::uint8_t>(steps_[e]);
    o.odom_dx_m(0.25f);
    o.has_supervision(sup);
    if (sup) {
      o.proj_bits()[3] = static_cast<std::uint8_t>(0x5A + e);
      o.true_dx_m(0.24f);
      o.true_dtheta_rad(0.01f);
    }
    return o;
  }
  std::map<service::EnvId, std::uint32_t> steps_;
};

service::ServiceConfig service_config(int domain) {
  service::ServiceConfig c;
  c.dds.domain_id = domain;
  c.dds.participant_name = "test-server";
  c.pool = service::EnvPoolConfig{2, {"scene_a"}};
  return c;
}

TEST(DdsEnvs, PassesRgbAndSupervisionWhenAsked) {
  SupervisingSeam seam;
  service::DdsService server(service_config(166), &seam);
  server.start();
  dds::DdsConfig wc;
  wc.domain_id = 166;
  wc.participant_name = "test-worker";
  service::WorkerClient client(wc);
  ASSERT_TRUE(client.wait_for_server(10s));
  const std::vector<service::EnvId> ids = client.join(2, 5s);
  ASSERT_EQ(ids.size(), 2u);
  for (bool supervision : {true, false}) {
    DdsEnvsConfig c;
    c.want_supervision = supervision;
    auto episode = [](std::size_t) {
      DdsEpisode e;
      e.scene = "scene_a";
      return e;
    };
    DdsEnvs envs(client, ids, episode, 2, c);
    envs.start(0, 0);
    envs.start(1, 1);
    const std::vector<std::size_t> slots{0, 1};
    const std::vector<motion::Action> actions{motion::Action::Forward, motion::Action::TurnLeft};
    envs.step(slots, actions);
    for (std::size_t k = 0; k < 2; ++k) {
      const policies::AgentObservation o = envs.observation(k);
      ASSERT_EQ(o.rgb.size(), msg::kRgbBytes);
      EXPECT_EQ(o.width, 128);
      EXPECT_EQ(o.rgb[0], 10 + ids[k]);
      EXPECT_EQ(o.rgb[49151], 1);  // the step's frame, not the reset's
      EXPECT_EQ(o.has_supervision, supervision);
      if (supervision) {
        ASSERT_EQ(o.proj_bits.size(), msg::kProjBytes);
        EXPECT_EQ(o.proj_bits[3], 0x5A + ids[k]);
        EXPECT_FLOAT_EQ(o.true_change.x, 0.24f);
        EXPECT_FLOAT_EQ(o.true_change.theta, 0.01f);
      } else {
        EXPECT_TRUE(o.proj_bits.empty());
      }
    }
  }
}

// The server dies mid-episode (its participant deleted): the two episodes in progress end as lost, the client
// rejoins the other server, and run_episodes runs them again there, so all four episodes have results.
TEST(DdsEnvs, ALostServersEpisodesAreRunAgainOnAnother) {
  SupervisingSeam seam1, seam2;
  service::ServiceConfig c1 = service_config(191), c2 = service_config(191);
  c1.name = "s1";
  c2.name = "s2";
  auto s1 = std::make_unique<service::DdsService>(c1, &seam1);
  service::DdsService s2(c2, &seam2);
  s1->start();
  s2.start();
  dds::DdsConfig wc;
  wc.domain_id = 191;
  wc.participant_name = "test-worker";
  service::WorkerClient client(wc);
  ASSERT_TRUE(client.wait_for_server(10s));
  client.set_choice({"s1", {}});
  const std::vector<service::EnvId> ids = client.join(2, 5s);
  ASSERT_EQ(client.server(), "s1");
  client.set_choice({});

  DdsEnvsConfig c;
  c.max_steps = 20;
  c.timeout = 3s;
  c.failover = true;
  auto episode = [](std::size_t i) {
    DdsEpisode e;
    e.scene = "scene_a";
    e.episode_id = i;
    e.start.episode_id = "ep" + std::to_string(i);
    e.start.scene_id = "scene_a";
    return e;
  };
  DdsEnvs envs(client, ids, episode, 4, c);
  policies::AgentStackConfig sc;
  sc.set_camera(128, 128, 90.0, 1.25);
  sc.mapper.map_size = 240;
  sc.max_steps = 20;
  sc.threads = 1;
  const std::unique_ptr<policies::Policy> policy = policies::make_policy("random", 2);
  policies::AgentStack stack(sc, *policy);
  policies::EpisodeHooks hooks;
  hooks.retry_lost = true;
  std::vector<std::string> lost;
  hooks.on_episode_lost = [&](std::size_t, const policies::EpisodeRecord& r) { lost.push_back(r.episode_id); };
  int rounds = 0;
  hooks.on_step = [&](std::size_t env) {
    if (env == 0 && ++rounds == 5) s1.reset();  // mid-episode: the server goes away
  };
  const std::vector<policies::EpisodeRecord> records = policies::run_episodes(stack, envs, hooks);
  EXPECT_EQ(lost, (std::vector<std::string>{"ep0", "ep1"}));
  EXPECT_EQ(envs.failovers(), 1u);
  EXPECT_EQ(envs.lost_episodes(), 2u);
  EXPECT_EQ(client.server(), "s2");
  ASSERT_EQ(records.size(), 4u);
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_EQ(records[i].episode_id, "ep" + std::to_string(i));
    EXPECT_GT(records[i].steps, 0);
    EXPECT_EQ(records[i].attempts, i < 2 ? 2 : 1) << records[i].episode_id;
  }
  EXPECT_EQ(s2.stats().envs_assigned, 2u);
}

}  // namespace
}  // namespace ans::worker
