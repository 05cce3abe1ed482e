// The agent stack's round structure: one Perception::update and one Policy::act_batch per round, over all of the
// round's envs (what lets the learned agent run each network once per round).
#include "agent/policies/agent_stack.h"

#include <gtest/gtest.h>

#include <atomic>

#include "agent/policies/explorer.h"
#include "tests/server/sim/test_scenes.h"

namespace ans::policies {
namespace {

class CountingPerception final : public Perception {
 public:
  explicit CountingPerception(const mapping::Mapper& mapper) : depth_(mapper) {}
  std::string_view name() const override { return "counting"; }
  void reset(std::size_t, const EpisodeStart&) override { ++resets; }
  void update(std::span<const std::size_t> envs, std::span<const AgentObservation> obs, std::span<Pose2> T,
              std::span<mapping::MapState> maps, const ParallelFor& parallel) override {
    sizes.push_back(envs.size());
    for (const AgentObservation& o : obs) rgb_ok += o.rgb.size() == static_cast<std::size_t>(o.width) * o.height * 3;
    depth_.update(envs, obs, T, maps, parallel);
  }
  std::vector<std::size_t> sizes;
  int resets = 0, rgb_ok = 0;

 private:
  DepthPerception depth_;
};

class CountingPolicy final : public Policy {
 public:
  explicit CountingPolicy(std::size_t n) : Policy(n) {}
  std::string_view name() const override { return "counting"; }
  void reset(std::size_t, const nav::GridSpec&, std::uint64_t) override {}
  motion::Action act(std::size_t, const PolicyInput& in) override {
    with_obs += in.obs != nullptr && in.map != nullptr;
    return motion::Action::TurnLeft;
  }
  void act_batch(std::span<const std::size_t> envs, std::span<const PolicyInput> in, std::span<motion::Action> out,
                 const ParallelFor& parallel) override {
    sizes.push_back(envs.size());
    Policy::act_batch(envs, in, out, parallel);  // the default: act() per env in parallel
  }
  std::vector<std::size_t> sizes;
  std::atomic<int> with_obs{0};
};

TEST(AgentStack, OnePerceptionAndOnePolicyCallPerRound) {
  const auto scene = sim::SceneModel::build(sim::testing::box_room(4.0f, 4.0f));
  ExploreConfig c;
  c.sim.max_steps = 10;
  c.sim.render_threads = 2;
  c.mapper.map_size = 240;
  c.threads = 2;
  std::vector<sim::EpisodeSpec> eps(3);
  for (std::size_t k = 0; k < 3; ++k) {
    eps[k].scene = scene;
    eps[k].T_world_start = {1.0 + k, 2.0, 0.0};
    eps[k].seed = k;
    eps[k].id = "ep" + std::to_string(k);
  }
  CountingPolicy policy(3);
  mapping::MapperConfig mc = c.mapper;
  mc.projection.width = c.sim.camera.width;
  mc.projection.height = c.sim.camera.height;
  const mapping::Mapper mapper(mc);
  CountingPerception perception(mapper);
  Explorer ex(c, motion::MotionModel::builtin("locobot"), policy, &perception);
  const auto records = ex.run(eps);
  ASSERT_EQ(records.size(), 3u);
  EXPECT_EQ(records[0].steps, 10);
  EXPECT_EQ(perception.resets, 3);
  // The reset round, then 10 step rounds; every round carries all three envs (the last one: all done, so the
  // policy's round is empty).
  EXPECT_EQ(perception.sizes, std::vector<std::size_t>(11, 3));
  std::vector<std::size_t> acted(10, 3);
  acted.push_back(0);
  EXPECT_EQ(policy.sizes, acted);
  EXPECT_EQ(policy.with_obs.load(), 30);
  EXPECT_EQ(perception.rgb_ok, 33);
}

class ForwardPolicy final : public Policy {
 public:
  explicit ForwardPolicy(std::size_t n) : Policy(n) {}
  std::string_view name() const override { return "forward"; }
  void reset(std::size_t, const nav::GridSpec&, std::uint64_t) override {}
  motion::Action act(std::size_t, const PolicyInput&) override { return motion::Action::Forward; }
};

// A scene larger than the map around the start (real buildings, MP3D houses): the agent that drives to the map's
// edge ends its episode there, marked, instead of the planner throwing and failing the whole run.
TEST(AgentStack, AnAgentAtTheEdgeOfItsMapEndsItsEpisode) {
  const auto scene = sim::SceneModel::build(sim::testing::box_room(12.0f, 3.0f));
  ExploreConfig c;
  c.sim.max_steps = 40;
  c.sim.render_threads = 1;
  c.mapper.map_size = 80;  // 4 m across: the edge is 2 m from the start
  c.threads = 1;
  std::vector<sim::EpisodeSpec> eps(1);
  eps[0].scene = scene;
  eps[0].T_world_start = {1.0, 1.5, 0.0};  // facing +x, 10 m of free floor ahead
  eps[0].id = "long";
  ForwardPolicy policy(1);
  Explorer ex(c, motion::MotionModel::builtin("ideal"), policy);
  const auto records = ex.run(eps);
  ASSERT_EQ(records.size(), 1u);
  EXPECT_TRUE(records[0].left_map);
  EXPECT_FALSE(records[0].stopped);  // not a PointGoal stop
  // ~0.25 m a step: past 1.5 m (the edge less its 0.5 m margin) after 7 steps, the Stop is the 8th; the agent was
  // never outside its map (2 m from the start).
  EXPECT_EQ(records[0].steps, 8);
  for (const Pose2& p : records[0].true_trajectory) EXPECT_LT(p.x - 1.0, 2.0);
  EXPECT_GT(records[0].true_trajectory.back().x - 1.0, 1.5);
  // The same room with a map that holds it: no edge, the policy drives until the wall stops it.
  c.mapper.map_size = 480;
  Explorer big(c, motion::MotionModel::builtin("ideal"), policy);
  const auto wide = big.run(eps);
  EXPECT_FALSE(wide[0].left_map);
  EXPECT_EQ(wide[0].steps, 40);
}

}  // namespace
}  // namespace ans::policies
