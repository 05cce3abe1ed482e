// Fast Marching, GT projection, coverage update, mapper aggregation and planning on paper-sized inputs.
#include <benchmark/benchmark.h>

#include <cmath>

#include "agent/mapping/mapper.h"
#include "agent/planning/planner.h"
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

}  // namespace

BENCHMARK_MAIN();
