// Renderer throughput on inline tessellated indoor-like scenes (~50k and ~500k triangles), against the raw Embree
// baseline (depth-only packets, same rays, same pool). Run: build/tests/benchmark/ans_render_bench
// `ans bench render` is the user-facing benchmark on real scene files; this one needs no scene files.
#include <benchmark/benchmark.h>

#include <map>
#include <memory>
#include <random>
#include <vector>

#include "common/rng.h"
#include "server/render/bench_scene.h"
#include "server/render/renderer.h"

namespace ans::render {
namespace {

std::shared_ptr<const RenderScene> scene_for(int target) {
  static std::map<int, std::shared_ptr<const RenderScene>> cache;
  auto& s = cache[target];
  if (!s) s = RenderScene::build(tessellated_bench_scene(target, 7));
  return s;
}

std::vector<View> random_views(const RenderScene& scene, int n) {
  Rng rng = make_rng(11);
  std::uniform_real_distribution<double> ux(0.3, 13.7), uy(0.3, 9.7), ut(-kPi, kPi);
  std::vector<View> views;
  for (int i = 0; i < n; ++i) views.emplace_back(&scene, Pose2{ux(rng), uy(rng), ut(rng)}, 0.0);
  return views;
}

template <bool kShade>
void run(benchmark::State& state) {
  const auto scene = scene_for(static_cast<int>(state.range(0)));
  const int agents = static_cast<int>(state.range(1));
  const Renderer renderer(CameraConfig{}, 2);
  const auto views = random_views(*scene, agents);
  FrameBatch out;
  for (auto _ : state) {
    if constexpr (kShade) renderer.render(views, out);
    else renderer.render_depth_only(views, out);
    benchmark::DoNotOptimize(out.depth_all().data());
  }
  state.SetItemsProcessed(state.iterations() * agents);  // items = frames
  state.counters["triangles"] = static_cast<double>(scene->triangle_count());
  state.counters["Mrays/s"] = benchmark::Counter(static_cast<double>(state.iterations()) * agents * 128 * 128 / 1e6,
                                                 benchmark::Counter::kIsRate);
}

void BM_Render(benchmark::State& state) { run<true>(state); }
void BM_RawDepth(benchmark::State& state) { run<false>(state); }

void args(benchmark::internal::Benchmark* b) {
  for (int tris : {50'000, 500'000})
    for (int agents : {1, 8, 32}) b->Args({tris, agents});
  b->ArgNames({"tris", "agents"})->UseRealTime()->MinTime(1.0);
}

BENCHMARK(BM_Render)->Apply(args);
BENCHMARK(BM_RawDepth)->Apply(args);

}  // namespace
}  // namespace ans::render

BENCHMARK_MAIN();
