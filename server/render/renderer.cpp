#include "server/render/renderer.h"

#include <embree3/rtcore.h>
#include <pmmintrin.h>
#include <xmmintrin.h>

#include <oneapi/tbb/blocked_range.h>
#include <oneapi/tbb/parallel_for.h>
#include <oneapi/tbb/task_arena.h>
#include <oneapi/tbb/task_scheduler_observer.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <string>
#include <thread>
#include <vector>

#include "common/error.h"
#include "server/render/render_scene_data.h"
#include "server/render/shading.h"

namespace ans::render {
namespace {

constexpr int kTile = 4;  // 4x4 pixels = one 16-ray packet
constexpr unsigned kFtzDaz = _MM_FLUSH_ZERO_ON | _MM_DENORMALS_ZERO_ON;

// Sets FTZ/DAZ on every thread that joins the render arena (Embree is slow on denormals and asks for it), and
// restores the thread's previous mode when it leaves, so pool threads shared with other arenas are unaffected.
class FtzDazObserver : public tbb::task_scheduler_observer {
 public:
  explicit FtzDazObserver(tbb::task_arena& arena) : tbb::task_scheduler_observer(arena) { observe(true); }
  ~FtzDazObserver() override { observe(false); }
  void on_scheduler_entry(bool) override {
    saved_csr() = _mm_getcsr();
    _mm_setcsr(saved_csr() | kFtzDaz);
  }
  void on_scheduler_exit(bool) override { _mm_setcsr(saved_csr()); }

 private:
  static unsigned& saved_csr() {
    thread_local unsigned csr = 0;
    return csr;
  }
};

// A view resolved for ray generation: origin and the three camera axes, pre-scaled so that
// dir(row, col) = forward + col_a[col] * right + row_b[row] * up has unit forward component (t = z-depth).
struct Ray0 {
  float o[3], f[3], r[3], u[3];
};

Ray0 resolve(const View& view, const CameraConfig& camera) {
  const CameraPose3 pose = camera_pose(view, camera);
  Ray0 ray;
  for (int k = 0; k < 3; ++k) {
    ray.o[k] = static_cast<float>(pose.t_world_camera[k]);
    ray.f[k] = static_cast<float>(pose.R_world_camera(k, 0));
    ray.r[k] = static_cast<float>(-pose.R_world_camera(k, 1));  // right = -left
    ray.u[k] = static_cast<float>(pose.R_world_camera(k, 2));
  }
  return ray;
}

}  // namespace

struct Renderer::Impl {
  CameraConfig camera;
  int threads = 1;
  int tiles_x = 0, tiles_y = 0;
  std::vector<float> col_a, row_b;  // tangent-plane offsets of pixel centres
  tbb::task_arena arena;
  std::unique_ptr<FtzDazObserver> observer;
  bool avx512_shader = false;

  // One traced, not yet written 4x4 tile.
  struct Packet {
    RTCRayHit16 rh;
    alignas(64) int valid[16];
    const RenderScene::Data* scene;
    size_t view_index;
    int x0, y0, ncols, nrows;
  };

  template <bool kShade>
  void run(std::span<const View> views, FrameBatch& out) const;
  void trace(const Ray0& cam, const RenderScene::Data& scene, int tile, size_t view_index, bool prefetch,
             Packet& p) const;
  template <bool kShade>
  void finish(const Packet& p, FrameBatch& out) const;
};

Renderer::Renderer(const CameraConfig& camera, int threads) : impl_(std::make_unique<Impl>()) {
  camera.validate();
  if (threads < 0 || threads > 1024)
    throw Error("renderer: thread count must be in [0, 1024], got " + std::to_string(threads));
  Impl& m = *impl_;
  m.camera = camera;
  m.threads = threads == 0 ? static_cast<int>(std::max(1u, std::thread::hardware_concurrency())) : threads;
  m.tiles_x = (camera.width + kTile - 1) / kTile;
  m.tiles_y = (camera.height + kTile - 1) / kTile;
  const double tan_h = std::tan(deg2rad(camera.hfov_deg) / 2.0);
  const double tan_v = tan_h * camera.height / camera.width;
  // Padded to whole tiles: lanes past the image edge read the padding and are masked invalid.
  m.col_a.resize(m.tiles_x * kTile);
  m.row_b.resize(m.tiles_y * kTile);
  for (size_t c = 0; c < m.col_a.size(); ++c)
    m.col_a[c] = static_cast<float>(((c + 0.5) / camera.width * 2.0 - 1.0) * tan_h);
  for (size_t r = 0; r < m.row_b.size(); ++r)
    m.row_b[r] = static_cast<float>((1.0 - (r + 0.5) / camera.height * 2.0) * tan_v);
  // One slot for the calling thread, threads - 1 pool workers; created here, once.
  m.arena.initialize(m.threads, 1);
  const char* portable = std::getenv("ANS_RENDER_PORTABLE_SHADER");
  m.avx512_shader = cpu_has_avx512() && !(portable && std::string(portable) == "1");
  m.observer = std::make_unique<FtzDazObserver>(m.arena);
}

Renderer::~Renderer() = default;

const CameraConfig& Renderer::camera() const { return impl_->camera; }
int Renderer::threads() const { return impl_->threads; }

void Renderer::render(std::span<const View> views, FrameBatch& out) const { impl_->run<true>(views, out); }
void Renderer::render_depth_only(std::span<const View> views, FrameBatch& out) const { impl_->run<false>(views, out); }

template <bool kShade>
void Renderer::Impl::run(std::span<const View> views, FrameBatch& out) const {
  for (size_t i = 0; i < views.size(); ++i)
    if (!views[i].scene) throw Error("renderer: view " + std::to_string(i) + " has no scene");
  out.resize(views.size(), camera);
  if (views.empty()) return;
  const int tiles = tiles_x * tiles_y;
  const size_t total = views.size() * tiles;
  // Enough tasks for load balance over views with different costs, few enough to keep per-task overhead small.
  const size_t grain = std::max<size_t>(8, static_cast<size_t>(tiles) / 16);
  auto* self = const_cast<Impl*>(this);  // task_arena::execute is not const; the arena itself is thread-safe
  self->arena.execute([&] {
    const unsigned caller_csr = _mm_getcsr();
    _mm_setcsr(caller_csr | kFtzDaz);
    tbb::parallel_for(tbb::blocked_range<size_t>(0, total, grain), [&](const tbb::blocked_range<size_t>& range) {
      size_t view_index = std::numeric_limits<size_t>::max();
      Ray0 cam{};
      const RenderScene::Data* scene = nullptr;
      // Software pipeline, one tile deep: shade tile i while the prefetches of its hit triangles' shading records
      // were overlapped with tracing tile i + 1 (the record misses otherwise dominate shading time).
      Packet packets[2];
      int pending = -1;
      for (size_t item = range.begin(); item != range.end(); ++item) {
        const size_t vi = item / tiles;
        if (vi != view_index) {  // ranges are contiguous, so this resolves each view about once per task
          view_index = vi;
          cam = resolve(views[vi], camera);
          scene = &views[vi].scene->data();
        }
        const int cur = pending == 0 ? 1 : 0;
        trace(cam, *scene, static_cast<int>(item % tiles), vi, kShade, packets[cur]);
        if (pending >= 0) finish<kShade>(packets[pending], out);
        pending = cur;
      }
      if (pending >= 0) finish<kShade>(packets[pending], out);
    });
    _mm_setcsr(caller_csr);
  });
}

void Renderer::Impl::trace(const Ray0& cam, const RenderScene::Data& scene, int tile, size_t view_index,
                           bool prefetch, Packet& p) const {
  const int x0 = (tile % tiles_x) * kTile, y0 = (tile / tiles_x) * kTile;
  p.scene = &scene;
  p.view_index = view_index;
  p.x0 = x0;
  p.y0 = y0;
  p.ncols = std::min(kTile, camera.width - x0);
  p.nrows = std::min(kTile, camera.height - y0);
  // Branch-free lane loops over contiguous arrays, so the compiler vectorises the packet set-up.
  const float* ca = &col_a[x0];  // padded to whole tiles
  const float* rb = &row_b[y0];
  RTCRayHit16& rh = p.rh;
  alignas(64) float a[16], b[16];
  for (int k = 0; k < 16; ++k) {
    a[k] = ca[k & 3];
    b[k] = rb[k >> 2];
    p.valid[k] = ((k & 3) < p.ncols && (k >> 2) < p.nrows) ? -1 : 0;
  }
  for (int k = 0; k < 16; ++k) {
    rh.ray.org_x[k] = cam.o[0];
    rh.ray.org_y[k] = cam.o[1];
    rh.ray.org_z[k] = cam.o[2];
    rh.ray.dir_x[k] = cam.f[0] + a[k] * cam.r[0] + b[k] * cam.u[0];
    rh.ray.dir_y[k] = cam.f[1] + a[k] * cam.r[1] + b[k] * cam.u[1];
    rh.ray.dir_z[k] = cam.f[2] + a[k] * cam.r[2] + b[k] * cam.u[2];
    rh.ray.tnear[k] = 0.0f;
    rh.ray.tfar[k] = std::numeric_limits<float>::infinity();
    rh.ray.time[k] = 0.0f;
    rh.ray.mask[k] = 0xFFFFFFFFu;
    rh.ray.id[k] = static_cast<unsigned>(k);
    rh.ray.flags[k] = 0;
    rh.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0][k] = RTC_INVALID_GEOMETRY_ID;
    // Embree leaves u, v of missed lanes untouched; the shader multiplies them by 0, and 0 x NaN garbage made
    // missed pixels white now and then.
    rh.hit.u[k] = 0.0f;
    rh.hit.v[k] = 0.0f;
  }
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  rtcIntersect16(p.valid, scene.scene, &ctx, &rh);
  if (prefetch) prefetch_shading(scene, rh);
}

template <bool kShade>
void Renderer::Impl::finish(const Packet& p, FrameBatch& out) const {
  const RTCRayHit16& rh = p.rh;
  const RenderScene::Data& scene = *p.scene;
  const float max_depth = static_cast<float>(camera.max_depth_m);
  alignas(64) float z[16];
  for (int k = 0; k < 16; ++k)
    z[k] = rh.hit.geomID[k] != RTC_INVALID_GEOMETRY_ID && rh.ray.tfar[k] <= max_depth ? rh.ray.tfar[k] : 0.0f;
  alignas(64) uint8_t shaded[48];
  if constexpr (kShade) {
    if (avx512_shader) shade_packet_avx512(scene, rh, shaded);
    else shade_packet(scene, rh, shaded);
  }
  float* depth = out.depth(p.view_index).data();
  uint8_t* rgb = kShade ? out.rgb(p.view_index).data() : nullptr;
  uint16_t* mat = kShade && camera.material_ids ? out.material_id(p.view_index).data() : nullptr;
  const int W = camera.width;
  for (int ry = 0; ry < p.nrows; ++ry) {  // one contiguous run of ncols pixels per tile row
    const size_t px = static_cast<size_t>(p.y0 + ry) * W + p.x0;
    std::copy_n(z + kTile * ry, p.ncols, depth + px);
    if constexpr (kShade) {
      std::copy_n(shaded + 3 * kTile * ry, 3 * p.ncols, rgb + 3 * px);
      if (mat)
        for (int cx = 0; cx < p.ncols; ++cx) {
          const int k = kTile * ry + cx;
          mat[px + cx] = rh.hit.geomID[k] != RTC_INVALID_GEOMETRY_ID
                             ? static_cast<uint16_t>(scene.tri[rh.hit.primID[k]].material + 1)
                             : uint16_t{0};
        }
    }
  }
}

}  // namespace ans::render
