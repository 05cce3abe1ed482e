// `ans bench render`: batched renderer throughput on scene files (or synthetic scenes), against the raw Embree
// baseline (depth-only primary packets on the same rays and pool), measured interleaved in the same run so that
// machine load hits both alike.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <memory>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "apps/ans/camera_options.h"
#include "apps/ans/commands.h"
#include "apps/ans/dataset_options.h"
#include "server/sim/mesh_folder.h"
#include "common/error.h"
#include "common/log.h"
#include "common/rng.h"
#include "server/nav/top_down.h"
#include "server/render/bench_scene.h"
#include "server/render/renderer.h"
#include "server/scene/loader.h"

namespace ans::cli {
namespace {

namespace fs = std::filesystem;
using render::RenderScene;

struct BenchRenderOptions {
  std::string scenes;
  std::vector<int> agents{32};
  int frames = 100;
  int threads = 0;
  int width = 128, height = 128;
  std::string up_axis = "y";
  bool per_scene = false;
  bool robust = false, compact = false;
  std::string poses = "navigable";
  std::vector<std::string> drop_materials;
  uint64_t seed = 1;
  DatasetOptions data;
  CameraOptions camera;
};

// Where the agents of one scene may stand: navigable cell centres (the poses a user's episodes have) or, with
// --poses bounds, anywhere inside the scene bounds (inside walls and furniture, outside the house).
struct PoseSpace {
  double floor_z = 0.0;
  std::vector<Eigen::Vector2d> xy;          // navigable cell centres; empty = bounds mode
  Eigen::Vector3f lo{0, 0, 0}, hi{0, 0, 0};  // scene bounds
};

// Triangle shape statistics (BVH quality depends on them): aspect = longest edge / height on it.
nlohmann::json mesh_stats(const scene::Mesh& m) {
  std::vector<double> aspect, area;
  aspect.reserve(m.triangle_count());
  area.reserve(m.triangle_count());
  double total = 0.0;
  for (size_t t = 0; t < m.triangle_count(); ++t) {
    const Eigen::Vector3f a = m.positions[m.indices[3 * t]], b = m.positions[m.indices[3 * t + 1]],
                          c = m.positions[m.indices[3 * t + 2]];
    const double l2 = std::max({(b - a).squaredNorm(), (c - b).squaredNorm(), (a - c).squaredNorm()});
    const double ar = 0.5 * static_cast<double>((b - a).cross(c - a).norm());
    total += ar;
    area.push_back(ar);
    aspect.push_back(ar > 0 ? l2 / (2.0 * ar) : 1e9);
  }
  auto pct = [](std::vector<double> v, double q) {
    if (v.empty()) return 0.0;
    const size_t k = std::min(v.size() - 1, static_cast<size_t>(q * static_cast<double>(v.size())));
    std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
    return v[k];
  };
  const double slivers =
      static_cast<double>(std::count_if(aspect.begin(), aspect.end(), [](double x) { return x > 10.0; }));
  return {{"surface_m2", total},
          {"area_m2_median", pct(area, 0.5)},
          {"area_m2_max", pct(area, 1.0)},
          {"aspect_median", pct(aspect, 0.5)},
          {"aspect_p99", pct(aspect, 0.99)},
          {"aspect_over_10", slivers / static_cast<double>(std::max<size_t>(1, aspect.size()))}};
}

// Removes the triangles whose material name starts with one of the prefixes (--drop-material, for diagnosis).
void drop_materials(scene::Mesh& m, const std::vector<std::string>& prefixes) {
  if (prefixes.empty()) return;
  std::vector<uint32_t> indices, tri_mat;
  for (size_t t = 0; t < m.triangle_count(); ++t) {
    const std::string& name = m.materials[m.triangle_material[t]].name;
    bool drop = false;
    for (const auto& p : prefixes) drop |= name.rfind(p, 0) == 0;
    if (drop) continue;
    indices.insert(indices.end(), m.indices.begin() + 3 * t, m.indices.begin() + 3 * t + 3);
    tri_mat.push_back(m.triangle_material[t]);
  }
  require(!indices.empty(), "--drop-material: " + m.source + " has no triangles left");
  m.indices = std::move(indices);
  m.triangle_material = std::move(tri_mat);
}

struct LoadedScene {
  std::string name;
  std::shared_ptr<const RenderScene> scene;
  PoseSpace poses;
  nlohmann::json stats;
};

LoadedScene prepare(const std::string& name, scene::Mesh mesh, const BenchRenderOptions& o) {
  LoadedScene s{name, nullptr, {}, nullptr};
  // Poses come from the whole mesh (a dropped ceiling does not change where the agent can stand).
  s.poses.lo = mesh.bounds_min();
  s.poses.hi = mesh.bounds_max();
  s.poses.floor_z = s.poses.lo.z();
  if (o.poses == "navigable") {
    const nav::SceneMaps maps = nav::build_scene_maps(mesh);
    s.poses.floor_z = maps.floor_z;
    for (int iy = 0; iy < maps.spec.height; ++iy)
      for (int ix = 0; ix < maps.spec.width; ++ix)
        if (maps.navigable.at(ix, iy)) s.poses.xy.push_back(maps.spec.center_of(ix, iy));
    require(!s.poses.xy.empty(), "bench render: " + name + " has no navigable cell (try --poses bounds)");
  }
  drop_materials(mesh, o.drop_materials);
  s.stats = mesh_stats(mesh);
  s.scene = RenderScene::build(mesh, {o.robust, o.compact});
  return s;
}

std::vector<LoadedScene> load_scenes(const BenchRenderOptions& o) {
  require(o.scenes.empty() == o.data.given(), "bench render: give one of --scenes and --dataset");
  std::vector<LoadedScene> out;
  const std::string synthetic = "synthetic:";
  if (o.scenes.rfind(synthetic, 0) == 0) {  // synthetic:50000,500000
    std::string list = o.scenes.substr(synthetic.size());
    size_t pos = 0;
    while (pos <= list.size()) {
      const size_t comma = std::min(list.find(',', pos), list.size());
      const std::string item = list.substr(pos, comma - pos);
      int tris = 0;
      try {
        tris = std::stoi(item);
      } catch (const std::exception&) {
        throw Error("--scenes " + o.scenes + ": '" + item + "' is not a triangle count");
      }
      out.push_back(prepare("synthetic:" + item, render::tessellated_bench_scene(tris), o));
      pos = comma + 1;
    }
    return out;
  }
  std::vector<fs::path> files;
  const fs::path root(o.scenes);
  if (o.data.given()) {
    files = sim::habitat_scene_files(o.data.config("bench render", o.seed));
    require(!files.empty(), "bench render: no scene file of " + o.data.dataset + " exists under " + o.data.scene_dir);
  } else if (fs::is_directory(root)) {
    files = sim::find_mesh_files(root);  // recursive, any mesh format
    require(!files.empty(), "--scenes " + o.scenes + ": no mesh files in the folder");
  } else {
    require(fs::exists(root), "--scenes " + o.scenes + ": no such file or folder");
    files.push_back(root);
  }
  scene::LoadOptions lo;
  lo.up_axis = scene::parse_up_axis(o.up_axis);
  for (const auto& f : files) {
    out.push_back(prepare(f.filename().string(), scene::load_mesh(f, lo), o));
  }
  return out;
}

// Agents spread round-robin over the scenes, random headings, the camera at its height above the floor: at uniformly
// drawn navigable cells (what episodes see), or with --poses bounds at random points inside the scene bounds (10%
// margin) above the lowest point.
std::vector<render::View> make_views(const std::vector<const LoadedScene*>& scenes, int n, uint64_t seed) {
  Rng rng = make_rng(seed);
  std::uniform_real_distribution<double> u01(0.1, 0.9), heading(-kPi, kPi);
  std::vector<render::View> views;
  for (int i = 0; i < n; ++i) {
    const LoadedScene& s = *scenes[i % scenes.size()];
    const PoseSpace& p = s.poses;
    Eigen::Vector2d xy;
    if (!p.xy.empty()) {
      xy = p.xy[std::uniform_int_distribution<size_t>(0, p.xy.size() - 1)(rng)];
    } else {
      xy.x() = p.lo.x() + u01(rng) * (p.hi.x() - p.lo.x());
      xy.y() = p.lo.y() + u01(rng) * (p.hi.y() - p.lo.y());
    }
    views.emplace_back(s.scene.get(), Pose2{xy.x(), xy.y(), heading(rng)}, p.floor_z);
  }
  return views;
}

double process_cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

nlohmann::json rates(const std::vector<double>& seconds, const std::vector<double>& cpu_seconds, size_t agents,
                     size_t pixels) {
  double cpu = 0.0;
  for (double s : cpu_seconds) cpu += s;
  double total = 0.0;
  for (double s : seconds) total += s;
  std::vector<double> sorted = seconds;
  std::sort(sorted.begin(), sorted.end());
  const double frames = static_cast<double>(seconds.size() * agents);
  return {{"frames_per_s", frames / total},
          {"mrays_per_s", frames * pixels / total / 1e6},
          {"ms_per_batch", 1e3 * total / seconds.size()},
          {"ms_per_batch_median", 1e3 * sorted[sorted.size() / 2]},
          {"ms_per_batch_min", 1e3 * sorted.front()},
          {"cpu_ms_per_batch", 1e3 * cpu / seconds.size()}};
}

nlohmann::json run_one(const render::Renderer& renderer, const std::vector<render::View>& views, int frames) {
  render::FrameBatch out;
  for (int i = 0; i < 3; ++i) {  // warm-up: buffers, caches, pool threads
    renderer.render(views, out);
    renderer.render_depth_only(views, out);
  }
  // Wall time per batch, and the process's CPU time (all pool threads), which machine load disturbs less.
  std::vector<double> shaded(frames), raw(frames), shaded_cpu(frames), raw_cpu(frames);
  using clock = std::chrono::steady_clock;
  auto time = [&](bool shade, double& wall, double& cpu) {
    const double c0 = process_cpu_seconds();
    const auto t0 = clock::now();
    if (shade) renderer.render(views, out);
    else renderer.render_depth_only(views, out);
    wall = std::chrono::duration<double>(clock::now() - t0).count();
    cpu = process_cpu_seconds() - c0;
  };
  for (int f = 0; f < frames; ++f) {  // interleaved, alternating order: load and turbo hit both modes alike
    if (f % 2 == 0) {
      time(true, shaded[f], shaded_cpu[f]);
      time(false, raw[f], raw_cpu[f]);
    } else {
      time(false, raw[f], raw_cpu[f]);
      time(true, shaded[f], shaded_cpu[f]);
    }
  }
  double tris = 0.0;
  for (const auto& v : views) tris += static_cast<double>(v.scene->triangle_count());
  const size_t pixels = static_cast<size_t>(renderer.camera().width) * renderer.camera().height;
  nlohmann::json j;
  j["agents"] = views.size();
  j["triangles_mean"] = std::lround(tris / views.size());
  j["renderer"] = rates(shaded, shaded_cpu, views.size(), pixels);
  j["raw_embree"] = rates(raw, raw_cpu, views.size(), pixels);
  j["ratio"] = j["renderer"]["frames_per_s"].get<double>() / j["raw_embree"]["frames_per_s"].get<double>();
  j["ratio_median"] =
      j["raw_embree"]["ms_per_batch_median"].get<double>() / j["renderer"]["ms_per_batch_median"].get<double>();
  j["ratio_cpu"] =
      j["raw_embree"]["cpu_ms_per_batch"].get<double>() / j["renderer"]["cpu_ms_per_batch"].get<double>();
  return j;
}

std::string cpu_model() {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("model name", 0) == 0) return line.substr(line.find(':') + 2);
  return "unknown";
}

std::string utc_now() {
  const std::time_t t = std::time(nullptr);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&t));
  return buf;
}

void run_bench_render(const BenchRenderOptions& o) {
  require(o.frames >= 1, "--frames must be >= 1");
  require(o.threads >= 0, "--threads must be >= 0 (0 = all hardware threads)");
  for (int a : o.agents) require(a >= 1, "--agents: every count must be >= 1, got " + std::to_string(a));
  require(o.poses == "navigable" || o.poses == "bounds", "--poses must be navigable or bounds, got " + o.poses);
  render::CameraConfig camera;
  camera.width = o.width;
  camera.height = o.height;
  o.camera.apply(camera);
  const auto scenes = load_scenes(o);
  const render::Renderer renderer(camera, o.threads);

  nlohmann::json j;
  j["benchmark"] = "render";
  j["date"] = utc_now();
  j["machine"] = {{"hardware_threads", std::thread::hardware_concurrency()}, {"cpu_model", cpu_model()}};
  j["camera"] = {{"width", camera.width}, {"height", camera.height}, {"hfov_deg", camera.hfov_deg},
                 {"height_m", camera.height_m}};
  j["threads"] = renderer.threads();
  j["frames"] = o.frames;
  j["scene_flags"] = {{"robust", o.robust}, {"compact", o.compact}};
  j["poses"] = o.poses;
  if (!o.drop_materials.empty()) j["dropped_materials"] = o.drop_materials;
  std::vector<const LoadedScene*> all;
  for (const auto& s : scenes) {
    j["scenes"].push_back({{"name", s.name},
                           {"triangles", s.scene->triangle_count()},
                           {"build_ms", s.scene->build_ms()},
                           {"navigable_cells", s.poses.xy.size()},
                           {"mesh", s.stats}});
    all.push_back(&s);
  }
  for (int agents : o.agents) {
    nlohmann::json r = run_one(renderer, make_views(all, agents, o.seed), o.frames);
    r["scenes"] = "all";
    j["runs"].push_back(r);
    log::info("bench", "agents ", agents, " all scenes: ", r["renderer"]["frames_per_s"].get<double>(), " frames/s");
  }
  if (o.per_scene)  // scaling by triangle count
    for (const auto& s : scenes)
      for (int agents : o.agents) {
        nlohmann::json r = run_one(renderer, make_views({&s}, agents, o.seed), o.frames);
        r["scenes"] = s.name;
        j["runs"].push_back(r);
      }
  std::printf("%s\n", j.dump(1).c_str());
}

}  // namespace

void add_bench_render_command(CLI::App& app) {
  auto opts = std::make_shared<BenchRenderOptions>();
  CLI::App* cmd = bench_command(app).add_subcommand(
      "render", "Batched RGB-D renderer throughput vs a raw Embree depth-only baseline; prints JSON");
  cmd->add_option("--scenes", opts->scenes,
                  "Folder of scenes (searched recursively), one scene file (any format assimp reads), or "
                  "synthetic:TRIS[,TRIS...]");
  opts->data.add_to(*cmd);
  opts->camera.add_to(*cmd);
  cmd->add_option("--agents", opts->agents, "Agents per batch; a comma list sweeps (e.g. 1,8,32)")
      ->delimiter(',')
      ->capture_default_str();
  cmd->add_option("--frames", opts->frames, "Batches timed per run (each batch renders every agent once)")
      ->capture_default_str();
  cmd->add_option("--threads", opts->threads, "Render threads including the caller; 0 = all hardware threads")
      ->capture_default_str();
  cmd->add_option("--width", opts->width, "Image width in pixels")->capture_default_str();
  cmd->add_option("--height", opts->height, "Image height in pixels")->capture_default_str();
  cmd->add_option("--up-axis", opts->up_axis, "Up axis of the scene files: y|z")->capture_default_str();
  cmd->add_flag("--per-scene", opts->per_scene, "Also run each scene alone (scaling by triangle count)");
  cmd->add_flag("--robust", opts->robust, "Build scenes with RTC_SCENE_FLAG_ROBUST");
  cmd->add_flag("--compact", opts->compact, "Build scenes with RTC_SCENE_FLAG_COMPACT");
  cmd->add_option("--poses", opts->poses,
                  "Agent poses: navigable (random navigable cells of the scene's top-down map, as episodes) or "
                  "bounds (random points inside the scene bounds, walls and furniture included)")
      ->capture_default_str();
  cmd->add_option("--drop-material", opts->drop_materials,
                  "Render without the triangles whose material name starts with this (repeatable; for diagnosis)");
  cmd->add_option("--seed", opts->seed, "Seed of the random agent poses")->capture_default_str();
  cmd->callback([opts] { run_bench_render(*opts); });
}

}  // namespace ans::cli
