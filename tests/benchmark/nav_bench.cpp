// Fast Marching, GT projection, coverage update, mapper aggregation and planning on paper-sized inputs.
#include <benchmark/benchmark.h>

#include <cmath>
#include <chrono>
#include <map>

#include <memory>
#include <vector>

#include "agent/mapping/mapper.h"
#include "agent/planning/planner.h"
#include "agent/policies/explorer.h"
#include "agent/policies/planner_policy.h"
#include "common/rng.h"
#include "server/scene/generator.h"
#include "server/sim/scene_set.h"
#include "server/nav/fast_marching.h"
#include "server/nav/projection.h"

namespace {

using namespace ans;

nav::GridSpec square(int n) {
  nav::GridSpec s;
  s.width = s.height = n;
  s.origin = Eigen::Vector2d::Constant(-0.5 * n * s.cell_m);
  return s;
}

// A map with a few walls, like a partly explored house.
std::vector<uint8_t> walls(const nav::GridSpec& s) {
  std::vector<uint8_t> m(static_cast<size_t>(s.size()), 1);
  for (int k = 0; k < s.width; ++k) {
    if (k % 120 < 100) m[static_cast<size_t>(s.index(s.width / 3, k))] = 0;
    if ((k + 60) % 120 < 100) m[static_cast<size_t>(s.index(k, 2 * s.height / 3))] = 0;
  }
  return m;
}

void BM_FastMarching(benchmark::State& st) {
  const nav::GridSpec s = square(static_cast<int>(st.range(0)));
  const auto mask = walls(s);
  nav::FastMarching fm;
  for (auto _ : st) {
    fm.start(s, mask);
    fm.add_source_point({0.3, 0.2});
    fm.run();
    benchmark::DoNotOptimize(fm.distances().data());
  }
  st.counters["cells/s"] = benchmark::Counter(static_cast<double>(s.size()), benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_FastMarching)->Arg(240)->Arg(480)->Arg(960)->Unit(benchmark::kMillisecond);

std::vector<float> room_depth() {
  // A 3 m x 4 m room seen from its middle: floor below the horizon, walls above.
  std::vector<float> d(128 * 128);
  for (int r = 0; r < 128; ++r)
    for (int c = 0; c < 128; ++c) {
      const double v = r + 0.5 - 64, u = c + 0.5 - 64;
      const double wall = 2.5 / std::max(0.2, std::cos(std::atan(u / 64.0)));
      const double floor = v > 0 ? 1.25 * 64 / v : 1e9;
      d[static_cast<size_t>(r) * 128 + c] = static_cast<float>(std::min(wall * std::cos(std::atan(u / 64.0)), floor));
    }
  return d;
}

void BM_GtProjection(benchmark::State& st) {
  const nav::DepthProjector proj{nav::ProjectionConfig{}};
  const auto depth = room_depth();
  std::vector<float> out(2 * 64 * 64);
  for (auto _ : st) {
    proj.project(depth, out);
    benchmark::DoNotOptimize(out.data());
  }
}
BENCHMARK(BM_GtProjection)->Unit(benchmark::kMicrosecond);

void BM_MapperUpdate(benchmark::State& st) {
  mapping::MapperConfig cfg;
  cfg.bilinear = st.range(0) != 0;
  const mapping::Mapper mapper(cfg);
  mapping::MapState ms;
  mapper.reset(ms);
  const auto depth = room_depth();
  double theta = 0;
  for (auto _ : st) {
    mapper.update(ms, depth, {0.1, 0.2, theta += 0.1});
    benchmark::DoNotOptimize(ms.obstacle.data.data());
  }
}
BENCHMARK(BM_MapperUpdate)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

void BM_PlanOnMap(benchmark::State& st) {
  const nav::GridSpec s = square(static_cast<int>(st.range(0)));
  const auto mask = walls(s);
  std::vector<float> obstacle(mask.size());
  for (size_t k = 0; k < mask.size(); ++k) obstacle[k] = mask[k] ? 0.0f : 1.0f;
  const planning::Planner planner;
  planning::PlannerState ps;
  planner.reset(ps, s);
  for (auto _ : st) {
    auto r = planner.plan(ps, obstacle, {0.0, 0.0, 0.0}, {-5.0, 5.0});
    benchmark::DoNotOptimize(r);
  }
}
BENCHMARK(BM_PlanOnMap)->Arg(480)->Arg(960)->Unit(benchmark::kMillisecond);

// What the planner saw in an FBE episode on a generated large home (its map, pose estimate and goal after each
// step, and each step's motion), recorded once per map size, so a plan can be timed on a real sequence of maps.
struct RecordedEpisode {
  nav::GridSpec spec;
  struct Step {
    std::vector<float> obstacle;
    Pose2 before, after;
    bool forward = false;
    Eigen::Vector2d goal{0, 0};
  };
  std::vector<Step> steps;
};

const RecordedEpisode& recorded(int map_size) {
  static std::map<int, std::unique_ptr<RecordedEpisode>> cache;
  auto& slot = cache[map_size];
  if (slot) return *slot;
  slot = std::make_unique<RecordedEpisode>();
  scene::GeneratorConfig g;
  g.size = scene::SizeClass::Large;
  g.textures = false;
  g.target_triangles = 20000;
  const auto model = sim::SceneModel::build(scene::generate_scene(g, 11, "home11").mesh);
  Rng rng(7);
  sim::EpisodeSpec e;
  e.scene = model;
  e.T_world_start = sim::random_start(*model, rng);
  e.seed = 110;
  e.id = "home11:0";
  policies::ExploreConfig c;
  c.sim.max_steps = 250;
  c.mapper.map_size = map_size;
  c.threads = 1;
  policies::FbeConfig fbe;
  fbe.planner.guide_weight = 0.0f;  // recorded with the plain march, so every variant below plans the same maps
  fbe.planner.repair_field = false;
  policies::FbePolicy policy(1, fbe);
  policies::Explorer explorer(c, motion::MotionModel::builtin("locobot"), policy);
  Pose2 last{};
  explorer.on_step([&](const policies::Explorer& x, size_t env) {
    RecordedEpisode::Step st;
    st.obstacle = x.map(env).obstacle.data;
    st.before = last;
    st.after = last = x.T_map_agent(env);
    st.forward = std::hypot(st.after.x - st.before.x, st.after.y - st.before.y) > 0.01;
    st.goal = x.policy().long_term_goal(env).value_or(Eigen::Vector2d(st.after.x, st.after.y));
    slot->spec = x.map(env).obstacle.spec;
    slot->steps.push_back(std::move(st));
  });
  explorer.run(std::span<const sim::EpisodeSpec>(&e, 1));
  return *slot;
}

// One plan per recorded step, in order (with the motion marked as FBE does), with the guided march (arg 70) or the
// plain one (0, as before issue 31), the field repaired between plans to the same goal (1) or marched anew (0). Counters: cells the last march of a plan took, the share of unreachable goals
// and the mean time of each kind of plan.
void BM_PlanEpisode(benchmark::State& st) {
  const RecordedEpisode& ep = recorded(static_cast<int>(st.range(0)));
  planning::PlannerConfig cfg;
  cfg.guide_weight = static_cast<float>(st.range(1)) / 100.0f;
  cfg.repair_field = st.range(2) != 0;
  const planning::Planner planner(cfg);
  planning::PlannerState ps;
  std::uint64_t plans = 0, unreachable = 0, marched = 0;
  double t_ok = 0, t_bad = 0;
  for (auto _ : st) {
    planner.reset(ps, ep.spec);
    for (const auto& s : ep.steps) {
      planner.observe_motion(ps, s.before, s.after, s.forward);
      const auto t0 = std::chrono::steady_clock::now();
      auto r = planner.plan(ps, s.obstacle, s.after, s.goal);
      const double dt = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      (r.goal_reachable ? t_ok : t_bad) += dt;
      unreachable += r.goal_reachable ? 0 : 1;
      marched += static_cast<std::uint64_t>(ps.to_goal.cells_marched());
      benchmark::DoNotOptimize(r);
    }
    plans += ep.steps.size();
  }
  st.counters["plans/s"] = benchmark::Counter(static_cast<double>(plans), benchmark::Counter::kIsRate);
  // Mean time of a plan whose goal was reachable / not (the fallbacks' cost), milliseconds.
  st.counters["ms/reachable"] = 1e3 * t_ok / static_cast<double>(std::max<std::uint64_t>(plans - unreachable, 1));
  st.counters["ms/unreachable"] = 1e3 * t_bad / static_cast<double>(std::max<std::uint64_t>(unreachable, 1));
  st.counters["marched/plan"] = static_cast<double>(marched) / static_cast<double>(std::max<std::uint64_t>(plans, 1));
  st.counters["unreachable"] = static_cast<double>(unreachable) / static_cast<double>(std::max<std::uint64_t>(plans, 1));
}
// Args: map size, guide weight x 100 (0 = the plain march of every cell below the agent's distance), field repair.
BENCHMARK(BM_PlanEpisode)
    ->Args({480, 0, 0})
    ->Args({480, 70, 0})
    ->Args({480, 70, 1})
    ->Args({960, 0, 0})
    ->Args({960, 70, 0})
    ->Args({960, 70, 1})->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
