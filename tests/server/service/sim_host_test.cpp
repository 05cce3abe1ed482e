// SimHost on the real simulator (tiny inline scenes) and the Simulator's subset step it relies on.
#include "server/service/sim_host.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

#include "common/error.h"
#include "idl/step.h"
#include "server/service/observation_codec.h"
#include "tests/server/service/sim_fixtures.h"

namespace ans::service {
namespace {
using fixtures::room;

using motion::Action;

EpisodeCatalog catalog(std::uint64_t seed = 7) { return EpisodeCatalog({room("a", 5, 4), room("b", 4, 4)}, {}, seed); }

sim::SimConfig config(int max_steps = 50) {
  sim::SimConfig c;
  c.max_steps = max_steps;
  c.render_threads = 1;
  return c;
}

TEST(SimulatorSubsetStep, EqualsTheFullStepForThoseEnvsAndLeavesTheOthersAlone) {
  const EpisodeCatalog cat = catalog();
  const motion::MotionModel model = motion::MotionModel::builtin("locobot");
  sim::Simulator full(config(), model, 3), subset(config(), model, 3);
  for (std::size_t i = 0; i < 3; ++i) {
    full.reset(i, cat.episode(i == 1 ? "b" : "a", i).spec);
    subset.reset(i, cat.episode(i == 1 ? "b" : "a", i).spec);
  }
  const std::vector<float> env1_depth(subset.frames().depth(1).begin(), subset.frames().depth(1).end());
  const Action pattern[] = {Action::Forward, Action::TurnLeft, Action::Forward, Action::TurnRight, Action::Forward};
  const std::vector<std::size_t> envs{2, 0};  // out of order on purpose
  for (int k = 0; k < 20; ++k) {
    const Action a0 = pattern[k % 5], a2 = pattern[(k + 2) % 5];
    full.step(std::vector<Action>{a0, Action::Forward, a2});
    subset.step(envs, std::vector<Action>{a2, a0});
    for (std::size_t i : {std::size_t{0}, std::size_t{2}}) {
      const sim::EnvState &f = full.state(i), &s = subset.state(i);
      ASSERT_EQ(f.step, s.step);
      EXPECT_EQ(f.T_world_agent.x, s.T_world_agent.x) << "env " << i << " step " << k;
      EXPECT_EQ(f.T_world_agent.y, s.T_world_agent.y);
      EXPECT_EQ(f.T_world_agent.theta, s.T_world_agent.theta);
      EXPECT_EQ(f.last.odometry.x, s.last.odometry.x);
      EXPECT_EQ(f.last.collided, s.last.collided);
      EXPECT_EQ(f.last.covered_m2, s.last.covered_m2);
      ASSERT_EQ(std::memcmp(full.frames().depth(i).data(), subset.frames().depth(i).data(),
                            full.frames().depth(i).size_bytes()), 0) << "env " << i << " step " << k;
      ASSERT_EQ(std::memcmp(full.frames().rgb(i).data(), subset.frames().rgb(i).data(),
                            full.frames().rgb(i).size_bytes()), 0);
    }
  }
  EXPECT_EQ(subset.state(1).step, 0);
  EXPECT_EQ(full.state(1).step, 20);
  EXPECT_TRUE(std::equal(env1_depth.begin(), env1_depth.end(), subset.frames().depth(1).begin()));
}

TEST(SimulatorSubsetStep, RejectsDuplicatesUnknownEnvsAndMismatchedLists) {
  const EpisodeCatalog cat = catalog();
  sim::Simulator s(config(), motion::MotionModel::builtin("locobot"), 2);
  s.reset(0, cat.episode("a", 0).spec);
  EXPECT_THROW(s.step(std::vector<std::size_t>{0, 0}, std::vector<Action>{Action::Forward, Action::Forward}), Error);
  EXPECT_THROW(s.step(std::vector<std::size_t>{5}, std::vector<Action>{Action::Forward}), Error);
  EXPECT_THROW(s.step(std::vector<std::size_t>{0}, std::vector<Action>{}), Error);
  EXPECT_THROW(s.step(std::vector<std::size_t>{1}, std::vector<Action>{Action::Forward}), Error);  // never reset
  s.step(std::vector<std::size_t>{0}, std::vector<Action>{Action::Forward});  // still usable
  EXPECT_EQ(s.state(0).step, 1);
}

TEST(EpisodeCatalog, NamesEpisodesReproduciblyAndRejectsUnknownScenes) {
  const EpisodeCatalog a = catalog(7), b = catalog(7);
  const NamedEpisode e = a.episode("a", 3), f = b.episode("a", 3), g = a.episode("a", 4);
  EXPECT_EQ(e.spec.id, "a:3");
  EXPECT_EQ(e.spec.T_world_start.x, f.spec.T_world_start.x);
  EXPECT_EQ(e.spec.stream, f.spec.stream);
  EXPECT_NE(e.spec.stream, g.spec.stream);
  EXPECT_NE(e.spec.stream, a.episode("b", 3).spec.stream);
  EXPECT_FALSE(e.from_file);
  EXPECT_FALSE(e.spec.goal.has_value());
  EXPECT_THROW(a.episode("nope", 0), Error);
  EXPECT_THROW(EpisodeCatalog({room("a", 4, 4), room("a", 4, 4)}, {}, 1), Error);
}

TEST(SimHost, StepsOnlyTheListedEnvsAndFillsWireObservations) {
  const EpisodeCatalog cat = catalog();
  SimHost host(config(3), motion::MotionModel::builtin("locobot"), cat, 3);
  host.reset(1, "b", 2);
  msg::ObservationBatch batch;
  host.observe(std::vector<EnvId>{1}, false, batch);
  ASSERT_EQ(batch.envs().size(), 1u);
  const msg::EnvObservation& first = batch.envs()[0];
  EXPECT_TRUE(first.reset());
  EXPECT_EQ(first.episode_id(), 2u);
  EXPECT_EQ(first.step(), 0u);
  EXPECT_GT(first.covered_m2(), 0.0);
  EXPECT_EQ(first.world_x_m(), host.simulator().state(1).T_world_agent.x);

  batch.envs().clear();
  host.step(std::vector<EnvId>{2, 1}, std::vector<std::uint8_t>{0, 1}, true, batch);
  ASSERT_EQ(batch.envs().size(), 2u);
  EXPECT_EQ(batch.envs()[0].env_id(), 2u);
  EXPECT_EQ(batch.envs()[1].env_id(), 1u);
  EXPECT_EQ(host.simulator().state(0).step, 0);  // not listed: untouched
  const msg::EnvObservation& o = batch.envs()[1];
  EXPECT_FALSE(o.reset());
  EXPECT_EQ(o.step(), 1u);
  EXPECT_TRUE(o.has_supervision());
  const sim::StepResult& r = host.simulator().result(1);
  EXPECT_EQ(o.odom_dtheta_rad(), static_cast<float>(r.odometry.theta));
  EXPECT_EQ(o.true_dtheta_rad(), static_cast<float>(r.true_delta.theta));
  const std::span<const float> depth = host.simulator().frames().depth(1);
  for (std::size_t p = 0; p < depth.size(); p += 97) EXPECT_EQ(o.depth_mm()[p], codec::depth_to_mm(depth[p]));
  // The projection bits are the ground-truth patch.
  std::vector<float> cells(host.simulator().gt_projection(1).size());
  codec::unpack_bits(o.proj_bits(), cells);
  for (std::size_t c = 0; c < cells.size(); ++c) ASSERT_EQ(cells[c], host.simulator().gt_projection(1)[c] > 0.5f ? 1.0f : 0.0f);

  for (int k = 0; k < 2; ++k) {
    batch.envs().clear();
    host.step(std::vector<EnvId>{1}, std::vector<std::uint8_t>{0}, false, batch);
  }
  EXPECT_TRUE(batch.envs()[0].done());  // max_steps = 3
  EXPECT_FALSE(batch.envs()[0].has_supervision());
  EXPECT_THROW(host.reset(1, "nope", 0), Error);
}

// Two workers' requests stepped in one coalesced call give each env exactly what it gets when its request is
// stepped alone (per-env state and RNG streams), with each request's supervision choice; a duplicate env across
// slices fails before anything is stepped.
TEST(SimHost, CoalescedStepEqualsSteppingEachRequestAlone) {
  const EpisodeCatalog cat = catalog();
  const motion::MotionModel model = motion::MotionModel::builtin("locobot");
  SimHost together(config(), model, cat, 6), alone(config(), model, cat, 6);  // >= 4 fills: the parallel fill
  for (EnvId e = 0; e < 6; ++e) {
    together.reset(e, e % 2 ? "b" : "a", 3 + e);
    alone.reset(e, e % 2 ? "b" : "a", 3 + e);
  }
  const std::vector<EnvId> mine{2, 0, 4}, other{5, 3};
  msg::ObservationBatch t1, t2, a1, a2;
  for (int k = 0; k < 12; ++k) {
    const auto act = [k](int d) { return static_cast<std::uint8_t>((k + d) % 3); };
    const std::vector<std::uint8_t> act1{act(0), act(1), act(2)}, act2{act(1), static_cast<std::uint8_t>(k % 2)};
    t1.envs().clear();
    t2.envs().clear();
    a1.envs().clear();
    a2.envs().clear();
    const SimulatorSeam::StepSlice slices[] = {{mine, act1, true, &t1}, {other, act2, false, &t2}};
    ASSERT_TRUE(together.step_coalesced(slices));
    alone.step(mine, act1, true, a1);
    alone.step(other, act2, false, a2);
    for (const auto& [t, a] : {std::pair{&t1, &a1}, std::pair{&t2, &a2}}) {
      ASSERT_EQ(t->envs().size(), a->envs().size());
      for (std::size_t i = 0; i < t->envs().size(); ++i) {
        const msg::EnvObservation &x = t->envs()[i], &y = a->envs()[i];
        EXPECT_EQ(x.env_id(), y.env_id());
        EXPECT_EQ(x.step(), y.step());
        EXPECT_EQ(x.world_x_m(), y.world_x_m()) << "env " << x.env_id() << " step " << k;
        EXPECT_EQ(x.world_theta_rad(), y.world_theta_rad());
        EXPECT_EQ(x.odom_dx_m(), y.odom_dx_m());
        EXPECT_EQ(x.collided(), y.collided());
        EXPECT_EQ(x.has_supervision(), y.has_supervision());
        EXPECT_TRUE(x.rgb() == y.rgb());
        EXPECT_TRUE(x.depth_mm() == y.depth_mm());
        EXPECT_TRUE(x.proj_bits() == y.proj_bits());
        EXPECT_EQ(x.covered_m2(), y.covered_m2());
      }
    }
    EXPECT_TRUE(t1.envs()[0].has_supervision());
    EXPECT_FALSE(t2.envs()[0].has_supervision());
  }
  // Env 1 untouched by both.
  EXPECT_EQ(together.simulator().state(1).step, 0);
  const std::vector<std::uint8_t> one{0};
  const std::vector<EnvId> dup{2};
  const SimulatorSeam::StepSlice bad[] = {{dup, one, false, &t1}, {dup, one, false, &t2}};
  const int before = together.simulator().state(2).step;
  EXPECT_THROW(together.step_coalesced(bad), Error);
  EXPECT_EQ(together.simulator().state(2).step, before);
}

// The observations are encoded inside the simulator's parallel ground-truth region (two threads here); each must be
// exactly what the serial fill_observation gives from the state after the step, also when two requests share one
// batch, and a step that throws leaves every batch as it was.
TEST(SimHost, ParallelFillEqualsTheSerialFillAndAFailedStepLeavesTheBatches) {
  const EpisodeCatalog cat = catalog();
  const motion::MotionModel model = motion::MotionModel::builtin("locobot");
  sim::SimConfig c = config();
  c.render_threads = 2;
  SimHost host(c, model, cat, 6);
  for (EnvId e = 0; e < 6; ++e) host.reset(e, e % 2 ? "b" : "a", 11 + e);
  const std::vector<EnvId> a{4, 1}, b{0, 5, 2}, d{3};
  msg::ObservationBatch shared, own;
  for (int k = 0; k < 8; ++k) {
    const auto act = [k](int j) { return static_cast<std::uint8_t>((k + j) % 3); };
    const std::vector<std::uint8_t> aa{act(0), act(1)}, ba{act(2), act(0), act(1)}, da{act(2)};
    shared.envs().clear();
    own.envs().clear();
    const SimulatorSeam::StepSlice slices[] = {{a, aa, true, &shared}, {b, ba, false, &own}, {d, da, false, &shared}};
    ASSERT_TRUE(host.step_coalesced(slices));
    ASSERT_EQ(shared.envs().size(), 3u);
    ASSERT_EQ(own.envs().size(), 3u);
    const std::vector<std::pair<const msg::EnvObservation*, bool>> got{
        {&shared.envs()[0], true}, {&shared.envs()[1], true}, {&shared.envs()[2], false},
        {&own.envs()[0], false},   {&own.envs()[1], false},   {&own.envs()[2], false}};
    const std::vector<EnvId> order{4, 1, 3, 0, 5, 2};
    for (std::size_t i = 0; i < got.size(); ++i) {
      msg::EnvObservation ref;
      fill_observation(host.simulator(), order[i], host.episode_id(order[i]), got[i].second, ref);
      EXPECT_TRUE(*got[i].first == ref) << "env " << order[i] << " step " << k;
    }
  }
  const std::vector<EnvId> twice{2};
  const std::vector<std::uint8_t> one{0};
  const SimulatorSeam::StepSlice bad[] = {{twice, one, false, &own}, {twice, one, false, &shared}};
  EXPECT_THROW(host.step_coalesced(bad), Error);
  EXPECT_EQ(own.envs().size(), 3u);
  EXPECT_EQ(shared.envs().size(), 3u);
}

TEST(ObservationCodec, DepthAndBitsRoundTrip) {
  EXPECT_EQ(codec::depth_to_mm(0.0f), 0);
  EXPECT_EQ(codec::depth_to_mm(-1.0f), 0);
  EXPECT_EQ(codec::depth_to_mm(1.2346f), 1235);  // nearest millimetre
  EXPECT_EQ(codec::depth_to_mm(1.2344f), 1234);
  EXPECT_EQ(codec::depth_to_mm(100.0f), 65535);
  EXPECT_FLOAT_EQ(codec::mm_to_depth(1500), 1.5f);
  std::vector<float> cells{1, 0, 0, 1, 1, 0, 0, 0, 1};
  std::vector<std::uint8_t> bits(2);
  codec::pack_bits(cells, bits);
  EXPECT_EQ(bits[0], 0b00011001);
  EXPECT_EQ(bits[1], 0b1);
  std::vector<float> back(cells.size());
  codec::unpack_bits(bits, back);
  EXPECT_EQ(back, cells);
}

// depth_to_mm lost its std::nearbyint call (so the fill loop vectorises): it must still round exactly like it, ties
// to even, saturating, 0 for no return / NaN. (Checked once over all 2^32 float bit patterns; here a stride and
// every half-millimetre tie.)
TEST(ObservationCodec, DepthRoundsExactlyLikeNearbyint) {
  auto reference = [](float depth_m) -> std::uint16_t {
    if (!(depth_m > 0.0f)) return 0;
    const float mm = std::nearbyint(depth_m * 1000.0f);
    return mm >= 65535.0f ? std::uint16_t{65535} : static_cast<std::uint16_t>(mm);
  };
  std::size_t mismatches = 0;
  for (std::uint64_t b = 0; b <= 0xFFFFFFFFull; b += 9973) {
    const auto u = static_cast<std::uint32_t>(b);
    float f = 0.0f;
    std::memcpy(&f, &u, sizeof f);
    mismatches += codec::depth_to_mm(f) != reference(f) ? 1 : 0;
  }
  for (int half_mm = 1; half_mm < 2 * 65600; half_mm += 2) {
    const float f = static_cast<float>(half_mm) * 0.0005f;
    for (float g : {std::nextafter(f, 0.0f), f, std::nextafter(f, 100.0f)})
      mismatches += codec::depth_to_mm(g) != reference(g) ? 1 : 0;
  }
  EXPECT_EQ(mismatches, 0u);
  EXPECT_EQ(codec::depth_to_mm(0.0125f), reference(0.0125f));
  EXPECT_EQ(codec::depth_to_mm(std::numeric_limits<float>::quiet_NaN()), 0);
  EXPECT_EQ(codec::depth_to_mm(std::numeric_limits<float>::infinity()), 65535);
  EXPECT_EQ(codec::depth_to_mm(-std::numeric_limits<float>::infinity()), 0);
  EXPECT_EQ(codec::depth_to_mm(65.5349f), 65535);
  EXPECT_EQ(codec::depth_to_mm(65.5344f), 65534);
}

}  // namespace
}  // namespace ans::service
