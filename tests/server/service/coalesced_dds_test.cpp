// Coalescing end to end on the real simulator: two workers stepping at the same time (their requests stepped in one
// simulator call) get exactly the observations each gets stepping alone, for the same episodes and actions.
// Domain ids 177-178 (docs/DDS.md).
#include <gtest/gtest.h>

#include <thread>
#include <vector>

#include "idl/step.h"
#include "server/service/dds_service.h"
#include "server/service/sim_host.h"
#include "server/service/worker_client.h"
#include "tests/server/service/fixtures.h"
#include "tests/server/service/sim_fixtures.h"

namespace ans::service {
namespace {
using fixtures::worker_config;
using fixtures::room;
using namespace std::chrono_literals;

// What a worker saw at each step, minus the slot-dependent env id.
struct Seen {
  double x, y, theta;
  float odom_dx;
  bool collided;
  std::vector<std::uint8_t> rgb;
  std::vector<std::uint16_t> depth;
  bool operator==(const Seen&) const = default;
};

// Worker `index` resets its 2 (joined) envs to fixed episodes and steps them `steps` times with fixed actions.
std::vector<Seen> run_worker(WorkerClient& w, const std::vector<EnvId>& envs, int index, int steps) {
  msg::ObservationBatch b;
  for (std::size_t k = 0; k < envs.size(); ++k) {
    const std::vector<EnvId> one{envs[k]};
    EXPECT_EQ(w.reset(one, k == 0 ? "a" : "b", 10 * static_cast<std::uint64_t>(index) + k, b, 5s), std::nullopt);
  }
  std::vector<Seen> seen;
  for (int s = 0; s < steps; ++s) {
    const std::vector<std::uint8_t> actions{static_cast<std::uint8_t>((s + index) % 3),
                                            static_cast<std::uint8_t>((2 * s + 1) % 3)};
    if (w.step(envs, actions, b, 5s) != std::nullopt) {
      ADD_FAILURE() << "step refused";
      break;
    }
    for (const msg::EnvObservation& o : b.envs()) {
      seen.push_back({o.world_x_m(), o.world_y_m(), o.world_theta_rad(), o.odom_dx_m(), o.collided(),
                      std::vector<std::uint8_t>(o.rgb().begin(), o.rgb().end()),
                      std::vector<std::uint16_t>(o.depth_mm().begin(), o.depth_mm().end())});
    }
  }
  w.goodbye();
  return seen;
}

struct Server {
  Server(int domain, std::chrono::microseconds window)
      : catalog({room("a", 5, 4), room("b", 4, 4)}, {}, 7),
        host(sim_config(), motion::MotionModel::builtin("locobot"), catalog, 4),
        service(service_config(domain, window), &host) {
    service.start();
  }
  static sim::SimConfig sim_config() {
    sim::SimConfig c;
    c.max_steps = 100;
    c.render_threads = 1;
    return c;
  }
  ServiceConfig service_config(int domain, std::chrono::microseconds window) const {
    ServiceConfig c;
    c.dds.domain_id = domain;
    c.dds.participant_name = "test-server";
    c.pool = EnvPoolConfig{4, catalog.scene_ids()};
    c.coalesce_window = window;  // so the two workers' requests meet in one round every step
    return c;
  }
  EpisodeCatalog catalog;
  SimHost host;
  DdsService service;
};

TEST(DdsServiceCoalescing, ConcurrentWorkersGetTheObservationsTheyGetAlone) {
  constexpr int kSteps = 8;
  std::vector<Seen> alone[2], together[2];
  {
    Server server(177, 0us);
    for (int i = 0; i < 2; ++i) {
      WorkerClient w(worker_config(177));
      ASSERT_TRUE(w.wait_for_server(10s));
      const std::vector<EnvId> envs = w.join(2, 5s);
      ASSERT_EQ(envs.size(), 2u);
      alone[i] = run_worker(w, envs, i, kSteps);
    }
    EXPECT_EQ(server.service.stats().coalesced_rounds, 0u);
  }
  Server server(178, 300000us);
  WorkerClient w0(worker_config(178)), w1(worker_config(178));
  ASSERT_TRUE(w0.wait_for_server(10s));
  ASSERT_TRUE(w1.wait_for_server(10s));
  // Both join before either steps: a join waits for matching (up to 2 s), and with data-sharing one worker's
  // 8 steps can be over before the other's join is answered (then no round ever has two requests).
  const std::vector<EnvId> e0 = w0.join(2, 5s), e1 = w1.join(2, 5s);
  ASSERT_EQ(e0.size(), 2u);
  ASSERT_EQ(e1.size(), 2u);
  std::thread t([&] { together[1] = run_worker(w1, e1, 1, kSteps); });
  together[0] = run_worker(w0, e0, 0, kSteps);
  t.join();
  EXPECT_GT(server.service.stats().coalesced_rounds, 0u);
  EXPECT_FALSE(alone[0] == alone[1]);  // different episodes: the comparison below is not vacuous
  for (int i = 0; i < 2; ++i) {
    ASSERT_EQ(together[i].size(), 2u * kSteps);
    ASSERT_EQ(alone[i].size(), together[i].size());
    for (std::size_t k = 0; k < alone[i].size(); ++k)
      EXPECT_TRUE(alone[i][k] == together[i][k]) << "worker " << i << " obs " << k;
  }
}

}  // namespace
}  // namespace ans::service
