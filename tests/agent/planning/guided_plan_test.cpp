// The guided march (PlannerConfig::guide_weight, issue 31) against the plain Fast Marching it replaces, on the maps
// an FBE robot really builds: generated homes (walls, furniture, doors) seen from a moving, noisy robot. At every
// step of the episodes, both planners get the same map, pose estimate, goal and motion; their plans must agree
// (the same deterministic action on nearly every step, the short-term goal within a cell or two), and the guided
// one must march far fewer cells, or it would not be worth its difference.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "agent/planning/planner.h"
#include "agent/policies/explorer.h"
#include "agent/policies/planner_policy.h"
#include "common/rng.h"
#include "server/scene/generator.h"
#include "server/sim/scene_set.h"

namespace ans::planning {
namespace {

struct Comparison {
  int plans = 0, same_action = 0, same_reachability = 0, stg_within_2_cells = 0;
  double max_goal_distance_rel_error = 0.0;
  long long cells_plain = 0, cells_guided = 0;
};

void compare_on_fbe_episodes(int map_size, std::uint64_t scene_seed, Comparison& out) {
  scene::GeneratorConfig g;
  g.size = scene::SizeClass::Large;
  g.textures = false;
  g.target_triangles = 20000;
  const scene::GeneratedScene gen = scene::generate_scene(g, scene_seed, "home" + std::to_string(scene_seed));
  const auto model = sim::SceneModel::build(gen.mesh);
  Rng rng(scene_seed);
  std::vector<sim::EpisodeSpec> episodes;
  for (int k = 0; k < 2; ++k) {
    sim::EpisodeSpec e;
    e.scene = model;
    e.T_world_start = sim::random_start(*model, rng);
    e.seed = scene_seed * 10 + static_cast<std::uint64_t>(k);
    e.id = gen.id + ":" + std::to_string(k);
    episodes.push_back(e);
  }
  policies::ExploreConfig c;
  c.sim.max_steps = 300;
  c.sim.render_threads = 2;
  c.threads = 1;
  c.mapper.map_size = map_size;
  policies::FbeConfig fbe;
  fbe.planner.guide_weight = 0.0f;  // the robot itself follows the plain march: the maps are today's
  fbe.planner.repair_field = false;
  policies::FbePolicy policy(1, fbe);
  policies::Explorer explorer(c, motion::MotionModel::builtin("locobot"), policy);

  PlannerConfig plain_config, guided_config;
  plain_config.guide_weight = 0.0f;
  plain_config.repair_field = false;  // the reference: a plain march at every plan
  guided_config.guide_weight = PlannerConfig{}.guide_weight;  // the default
  const Planner plain(plain_config), guided(guided_config);
  PlannerState plain_state, guided_state;
  Pose2 last{};
  bool fresh = true;
  explorer.on_episode_end([&](const policies::Explorer&, size_t, const policies::EpisodeRecord&) { fresh = true; });
  explorer.on_step([&](const policies::Explorer& x, size_t env) {
    const nav::Grid<float>& obstacle = x.map(env).obstacle;
    const Pose2 now = x.T_map_agent(env);
    if (fresh) {  // a new episode
      fresh = false;
      plain.reset(plain_state, obstacle.spec);
      guided.reset(guided_state, obstacle.spec);
      last = now;
    }
    const bool forward = std::hypot(now.x - last.x, now.y - last.y) > 0.01;
    plain.observe_motion(plain_state, last, now, forward);
    guided.observe_motion(guided_state, last, now, forward);
    last = now;
    const auto goal = x.policy().long_term_goal(env);
    if (!goal) return;
    const PlanResult p = plain.plan(plain_state, obstacle.data, now, *goal);
    out.cells_plain += plain_state.to_goal.cells_marched();
    const PlanResult q = guided.plan(guided_state, obstacle.data, now, *goal);
    out.cells_guided += guided_state.to_goal.cells_marched();
    ++out.plans;
    out.same_action += deterministic_action(p, plain_config) == deterministic_action(q, guided_config);
    out.same_reachability += p.goal_reachable == q.goal_reachable;
    out.stg_within_2_cells += (p.short_term_goal - q.short_term_goal).norm() <= 2.0 * obstacle.spec.cell_m + 1e-9;
    if (std::isfinite(p.goal_distance_m) && p.goal_distance_m > 0.5 && p.goal_reachable && q.goal_reachable) {
      const double e = std::abs(q.goal_distance_m - p.goal_distance_m) / p.goal_distance_m;
      out.max_goal_distance_rel_error = std::max(out.max_goal_distance_rel_error, e);
    }
  });
  explorer.run(episodes);
}

void check(const Comparison& c, const char* what) {
  std::printf("%s: %d plans, same action %.4f, same reachability %.4f, short-term goal within 2 cells %.4f, "
              "max goal distance error %.4f, cells marched guided / plain %.3f\n",
              what, c.plans, c.same_action / double(c.plans), c.same_reachability / double(c.plans),
              c.stg_within_2_cells / double(c.plans), c.max_goal_distance_rel_error,
              double(c.cells_guided) / double(c.cells_plain));
  ASSERT_GT(c.plans, 400);
  EXPECT_GE(c.same_action, 0.98 * c.plans) << what;
  EXPECT_EQ(c.same_reachability, c.plans) << what;
  EXPECT_GE(c.stg_within_2_cells, 0.97 * c.plans) << what;
  EXPECT_LE(c.max_goal_distance_rel_error, 0.05) << what;
  EXPECT_LT(c.cells_guided, c.cells_plain / 2) << what << ": the guided march saves too little to be worth it";
}

TEST(GuidedPlan, AgreesWithThePlainMarchOnFbeMapsOfTheTrainingSize) {
  Comparison c;
  compare_on_fbe_episodes(480, 11, c);
  check(c, "map 480");
}

TEST(GuidedPlan, AgreesWithThePlainMarchOnFbeMapsOfTheEvaluationSize) {
  Comparison c;
  compare_on_fbe_episodes(960, 23, c);
  check(c, "map 960");
}

}  // namespace
}  // namespace ans::planning
