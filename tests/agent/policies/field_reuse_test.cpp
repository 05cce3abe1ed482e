// The planner's reuse of the goal's distance field (agent/planning/planner.h, issue 31) changes no plan: FBE
// episodes on generated homes (the kind of map the planner meets: walls and furniture seen from a moving, noisy
// robot), run once with the field reused and once marched at every plan, go the same way step for step (same true
// trajectory, goals and coverage curve). And the reuse happens on most plans, or the test would prove nothing.
#include <gtest/gtest.h>

#include <cstdio>
#include <memory>

#include "agent/policies/explorer.h"
#include "agent/policies/planner_policy.h"
#include "common/rng.h"
#include "server/scene/generator.h"
#include "server/sim/scene_set.h"

namespace ans::policies {
namespace {

struct Exploration {
  std::vector<EpisodeRecord> records;
  std::uint64_t reused = 0, marched = 0;
};

Exploration explore(const std::vector<sim::EpisodeSpec>& episodes, bool reuse) {
  ExploreConfig c;
  c.sim.max_steps = 300;
  c.sim.render_threads = 2;
  c.threads = 2;  // map 480 (the default): the training map
  FbeConfig fbe;
  fbe.planner.reuse_field = reuse;
  FbePolicy policy(2, fbe);
  Explorer explorer(c, motion::MotionModel::builtin("locobot"), policy);
  Exploration run;
  explorer.on_episode_end([&](const Explorer&, size_t env, const EpisodeRecord&) {
    run.reused += policy.planner_state(env).fields_reused;
    run.marched += policy.planner_state(env).fields_marched;
  });
  run.records = explorer.run(episodes);
  return run;
}

TEST(FieldReuse, FbeEpisodesGoTheSameWayWithAndWithoutIt) {
  scene::GeneratorConfig g;
  g.size = scene::SizeClass::Large;
  g.textures = false;
  g.target_triangles = 20000;
  std::vector<sim::EpisodeSpec> episodes;
  Rng rng(7);
  for (std::uint64_t seed : {11u}) {
    const scene::GeneratedScene gen = scene::generate_scene(g, seed, "home" + std::to_string(seed));
    const auto model = sim::SceneModel::build(gen.mesh);
    for (int k = 0; k < 2; ++k) {
      sim::EpisodeSpec e;
      e.scene = model;
      e.T_world_start = sim::random_start(*model, rng);
      e.seed = seed * 10 + static_cast<std::uint64_t>(k);
      e.id = gen.id + ":" + std::to_string(k);
      episodes.push_back(e);
    }
  }
  const Exploration reused = explore(episodes, true), marched = explore(episodes, false);
  ASSERT_EQ(reused.records.size(), marched.records.size());
  for (std::size_t i = 0; i < reused.records.size(); ++i) {
    const EpisodeRecord &a = reused.records[i], &b = marched.records[i];
    ASSERT_EQ(a.true_trajectory.size(), b.true_trajectory.size()) << a.episode_id;
    for (std::size_t t = 0; t < a.true_trajectory.size(); ++t) {
      ASSERT_EQ(a.true_trajectory[t].x, b.true_trajectory[t].x) << a.episode_id << " step " << t;
      ASSERT_EQ(a.true_trajectory[t].y, b.true_trajectory[t].y) << a.episode_id << " step " << t;
      ASSERT_EQ(a.true_trajectory[t].theta, b.true_trajectory[t].theta) << a.episode_id << " step " << t;
    }
    ASSERT_EQ(a.goals.size(), b.goals.size()) << a.episode_id;
    for (std::size_t k = 0; k < a.goals.size(); ++k) EXPECT_EQ(a.goals[k], b.goals[k]) << a.episode_id;
    EXPECT_EQ(a.curve_m2, b.curve_m2) << a.episode_id;
    EXPECT_EQ(a.collisions, b.collisions) << a.episode_id;
  }
  EXPECT_EQ(marched.reused, 0u);
  const double plans = static_cast<double>(reused.reused + reused.marched);
  std::printf("field reused on %llu of %.0f plans\n", static_cast<unsigned long long>(reused.reused), plans);
  EXPECT_GT(static_cast<double>(reused.reused) / plans, 0.25) << "the field was hardly ever reused: this proves little";
}

}  // namespace
}  // namespace ans::policies
