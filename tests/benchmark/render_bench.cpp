// Renderer throughput on inline tessellated indoor-like scenes (~50k and ~500k triangles), against the raw Embree
// baseline (depth-only packets, same rays, same pool). Run: build/tests/benchmark/ans_render_bench
// `ans bench render` is the user-facing benchmark on real scene files; this one needs no scene files.
#include <benchmark/benchmark.h>

#include <cmath>
#include <limits>
#include <map>
#include <memory>
#include <random>
#include <vector>

#include "common/rng.h"
#include <embree3/rtcore.h>
#include <oneapi/tbb/parallel_for.h>
#include <oneapi/tbb/task_arena.h>
#include <pmmintrin.h>
#include <xmmintrin.h>

#include "server/render/bench_scene.h"
#include "server/render/render_scene_data.h"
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

// The stream alternative to packets, to decide between them: rtcIntersect1M over `tiles` consecutive 4x4 tiles
// (16 * tiles rays, tile-ordered for coherence), depth only, on a 2-thread arena like the renderer's.
void BM_RawStream(benchmark::State& state) {
  const auto scene = scene_for(static_cast<int>(state.range(0)));
  const int agents = static_cast<int>(state.range(1)), tiles_per_stream = static_cast<int>(state.range(2));
  const CameraConfig cam;
  const auto views = random_views(*scene, agents);
  const int W = cam.width, H = cam.height, tiles_x = W / 4, tiles = tiles_x * (H / 4);
  const int streams_per_view = tiles / tiles_per_stream;
  std::vector<float> depth(static_cast<size_t>(agents) * W * H);
  tbb::task_arena arena(2);
  const double tan_h = std::tan(deg2rad(cam.hfov_deg) / 2.0);
  for (auto _ : state) {
    arena.execute([&] {
      _mm_setcsr(_mm_getcsr() | _MM_FLUSH_ZERO_ON | _MM_DENORMALS_ZERO_ON);
      tbb::parallel_for(0, agents * streams_per_view, [&](int item) {
        const int vi = item / streams_per_view, first_tile = (item % streams_per_view) * tiles_per_stream;
        const CameraPose3 pose = camera_pose(views[vi], cam);
        std::vector<RTCRayHit> rays(16 * tiles_per_stream);
        for (int t = 0; t < tiles_per_stream; ++t)
          for (int k = 0; k < 16; ++k) {
            const int tile = first_tile + t, row = (tile / tiles_x) * 4 + k / 4, col = (tile % tiles_x) * 4 + k % 4;
            const double a = ((col + 0.5) / W * 2 - 1) * tan_h, b = (1 - (row + 0.5) / H * 2) * tan_h;
            const Eigen::Vector3d d =
                pose.R_world_camera.col(0) - a * pose.R_world_camera.col(1) + b * pose.R_world_camera.col(2);
            RTCRayHit& r = rays[16 * t + k];
            r.ray.org_x = static_cast<float>(pose.t_world_camera.x());
            r.ray.org_y = static_cast<float>(pose.t_world_camera.y());
            r.ray.org_z = static_cast<float>(pose.t_world_camera.z());
            r.ray.dir_x = static_cast<float>(d.x());
            r.ray.dir_y = static_cast<float>(d.y());
            r.ray.dir_z = static_cast<float>(d.z());
            r.ray.tnear = 0.0f;
            r.ray.tfar = std::numeric_limits<float>::infinity();
            r.ray.time = 0.0f;
            r.ray.mask = 0xFFFFFFFFu;
            r.ray.id = 0;
            r.ray.flags = 0;
            r.hit.geomID = RTC_INVALID_GEOMETRY_ID;
            r.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
          }
        RTCIntersectContext ctx;
        rtcInitIntersectContext(&ctx);
        ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
        rtcIntersect1M(scene->data().scene, &ctx, rays.data(), static_cast<unsigned>(rays.size()), sizeof(RTCRayHit));
        for (size_t i = 0; i < rays.size(); ++i)
          depth[static_cast<size_t>(vi) * W * H + 16 * first_tile + i] =
              rays[i].hit.geomID != RTC_INVALID_GEOMETRY_ID ? rays[i].ray.tfar : 0.0f;
      });
    });
    benchmark::DoNotOptimize(depth.data());
  }
  state.SetItemsProcessed(state.iterations() * agents);
  state.counters["Mrays/s"] = benchmark::Counter(static_cast<double>(state.iterations()) * agents * W * H / 1e6,
                                                 benchmark::Counter::kIsRate);
}

void args(benchmark::internal::Benchmark* b) {
  for (int tris : {50'000, 500'000})
    for (int agents : {1, 8, 32}) b->Args({tris, agents});
  b->ArgNames({"tris", "agents"})->UseRealTime()->MinTime(1.0);
}

BENCHMARK(BM_Render)->Apply(args);
BENCHMARK(BM_RawDepth)->Apply(args);
BENCHMARK(BM_RawStream)
    ->ArgsProduct({{50'000, 500'000}, {8}, {1, 4, 16, 64}})
    ->ArgNames({"tris", "agents", "tiles_per_stream"})
    ->UseRealTime()
    ->MinTime(1.0);

}  // namespace
}  // namespace ans::render

BENCHMARK_MAIN();
