// DdsEnvs hands the agent stack the wire's RGB and, when asked for, the supervision (domain 166, docs/DDS.md).
#include "agent/worker/dds_envs.h"

#include <gtest/gtest.h>

#include <map>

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

}  // namespace
}  // namespace ans::worker
