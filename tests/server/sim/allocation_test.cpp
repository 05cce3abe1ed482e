// Stepping allocates nothing after reset: counts global operator new calls around Simulator::step().
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "server/sim/simulator.h"
#include "tests/server/sim/test_scenes.h"

namespace {
std::atomic<bool> g_counting{false};
std::atomic<long> g_allocations{0};
}  // namespace

void* operator new(std::size_t n) {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace ans::sim {
namespace {

// The whole step: motion model, collision, odometry, the batched render, GT projection and coverage.
TEST(Simulator, StepAllocatesNothingAfterReset) {
  const auto scene = SceneModel::build(testing::box_room(5.0f, 5.0f));
  SimConfig config;
  config.render_threads = 2;
  config.ground_truth = true;
  Simulator sim(config, motion::MotionModel::builtin("locobot"), 3);
  for (size_t i = 0; i < 3; ++i) {
    EpisodeSpec e;
    e.scene = scene;
    e.T_world_start = {1.0 + i, 2.5, 0.3 * i};
    e.seed = 1 + i;
    e.stream = i;
    sim.reset(i, e);
  }
  const std::vector<motion::Action> actions{motion::Action::Forward, motion::Action::TurnLeft,
                                            motion::Action::TurnRight};
  sim.step(actions);  // warm-up (first use of the thread pools)
  g_allocations = 0;
  g_counting = true;
  for (int k = 0; k < 50; ++k) sim.step(actions);
  g_counting = false;
  EXPECT_EQ(g_allocations.load(), 0);
}

}  // namespace
}  // namespace ans::sim
