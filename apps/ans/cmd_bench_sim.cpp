// `ans bench sim`: full environment steps/s (actuation + odometry noise, sliding collision, batched render, GT
// egocentric projection, coverage) against render-only (the same views through the same renderer), measured
// interleaved in the same run so that machine load hits both alike; plus episode reset time.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "apps/ans/camera_options.h"
#include "apps/ans/commands.h"
#include "apps/ans/dataset_options.h"
#include "common/error.h"
#include "common/log.h"
#include "common/rng.h"
#include "server/scene/generator.h"
#include "server/sim/scene_set.h"
#include "server/sim/simulator.h"

namespace ans::cli {
namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

struct BenchSimArgs {
  std::string scenes, scene;
  int envs = 8, steps = 400, rounds = 4, threads = 2, width = 128, height = 128, resets = 100;
  uint64_t seed = 1;
  bool no_ground_truth = false;
  DatasetOptions data;
  CameraOptions camera;
};

void run_bench_sim(const BenchSimArgs& a) {
  require(a.envs >= 1 && a.steps >= 1 && a.rounds >= 1 && a.resets >= 1, "bench sim: counts must be >= 1");
  require((a.scenes.empty() ? 0 : 1) + (a.scene.empty() ? 0 : 1) + (a.data.given() ? 1 : 0) <= 1,
          "bench sim: give at most one of --scenes, --scene and --dataset");
  const auto t_load = Clock::now();
  std::vector<sim::SceneEntry> scenes;
  if (a.data.given()) {
    scenes = sim::load_habitat_dataset(a.data.config("bench sim", a.seed)).scenes;
  } else if (!a.scenes.empty()) {
    scenes = sim::load_scene_folder(a.scenes);
  } else if (!a.scene.empty()) {
    scenes = sim::load_scene_file(a.scene);
  } else {
    // No data needed: one procedural small home, built in-process.
    scene::GeneratedScene g = scene::generate_scene(scene::GeneratorConfig{}, a.seed, "bench_small");
    sim::SceneEntry e;
    e.id = g.id;
    e.size_class = "small";
    e.model = sim::SceneModel::build(std::move(g.mesh));
    scenes.push_back(std::move(e));
  }
  const double load_s = seconds_since(t_load);

  sim::SimConfig config;
  config.camera.width = a.width;
  config.camera.height = a.height;
  a.camera.apply(config.camera);
  config.render_threads = a.threads;
  config.ground_truth = !a.no_ground_truth;
  config.max_steps = 1 << 30;  // no episode ends during the measurement
  const motion::MotionModel model = motion::MotionModel::builtin("locobot");
  sim::Simulator sim(config, model, static_cast<size_t>(a.envs));
  Rng rng = make_rng(a.seed, 77);
  auto episode = [&](size_t i, uint64_t k) {
    const sim::SceneEntry& s = scenes[k % scenes.size()];
    sim::EpisodeSpec e;
    e.scene = s.model;
    e.T_world_start = sim::random_start(*s.model, rng);
    e.seed = a.seed + k;
    e.stream = i;
    e.id = s.id + ":" + std::to_string(k);
    return e;
  };
  for (size_t i = 0; i < sim.size(); ++i) sim.reset(i, episode(i, i));

  std::vector<motion::Action> actions(sim.size());
  std::uniform_int_distribution<int> pick(0, 9);
  auto random_actions = [&] {
    // Mostly forward, like an exploring agent, so collisions and sliding are exercised.
    for (auto& act : actions) {
      const int r = pick(rng);
      act = r < 6 ? motion::Action::Forward : r < 8 ? motion::Action::TurnLeft : motion::Action::TurnRight;
    }
  };
  std::vector<render::View> views(sim.size());
  render::FrameBatch batch;
  for (int k = 0; k < 10; ++k) random_actions(), sim.step(actions);  // warm-up

  double full_s = 0.0, render_s = 0.0, motion_ms = 0.0, render_in_step_ms = 0.0, gt_ms = 0.0;
  long long full_steps = 0, render_frames = 0, collisions = 0;
  const int per_round = std::max(1, a.steps / a.rounds);
  for (int round = 0; round < a.rounds; ++round) {
    auto t0 = Clock::now();
    for (int k = 0; k < per_round; ++k) {
      random_actions();
      sim.step(actions);
      const auto& t = sim.last_timing();
      motion_ms += t.motion_ms, render_in_step_ms += t.render_ms, gt_ms += t.ground_truth_ms;
      for (size_t i = 0; i < sim.size(); ++i) collisions += sim.result(i).collided;
    }
    full_s += seconds_since(t0);
    full_steps += static_cast<long long>(per_round) * a.envs;
    for (size_t i = 0; i < sim.size(); ++i) {
      const sim::EnvState& s = sim.state(i);
      views[i] = render::View(&s.episode.scene->render_scene(), s.T_world_agent, s.episode.scene->floor_z());
    }
    t0 = Clock::now();
    for (int k = 0; k < per_round; ++k) sim.renderer().render(views, batch);
    render_s += seconds_since(t0);
    render_frames += static_cast<long long>(per_round) * a.envs;
  }

  std::vector<double> reset_ms;
  for (int k = 0; k < a.resets; ++k) {
    const size_t i = static_cast<size_t>(k) % sim.size();
    const sim::EpisodeSpec e = episode(i, 1000 + k);
    const auto t0 = Clock::now();
    sim.reset(i, e);
    reset_ms.push_back(seconds_since(t0) * 1e3);
  }
  std::sort(reset_ms.begin(), reset_ms.end());
  double reset_mean = 0.0;
  for (double v : reset_ms) reset_mean += v;
  reset_mean /= reset_ms.size();

  const double steps_per_s = full_steps / full_s, render_per_s = render_frames / render_s;
  const double n_steps = static_cast<double>(full_steps) / a.envs;
  char date[32];
  const std::time_t now = std::time(nullptr);
  std::strftime(date, sizeof(date), "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&now));
  size_t triangles = 0;
  for (const auto& s : scenes) triangles += s.model->mesh().triangle_count();
  const nlohmann::json out = {
      {"bench", "sim"},
      {"date", date},
      {"hardware_threads", std::thread::hardware_concurrency()},
      {"threads", a.threads},
      {"envs", a.envs},
      {"resolution", std::to_string(a.width) + "x" + std::to_string(a.height)},
      {"ground_truth", config.ground_truth},
      {"scenes", scenes.size()},
      {"mean_triangles", triangles / scenes.size()},
      {"scene_load_s", load_s},
      {"env_steps_per_s", steps_per_s},
      {"render_only_frames_per_s", render_per_s},
      {"full_over_render", steps_per_s / render_per_s},
      {"per_step_ms", {{"motion_collision_odometry", motion_ms / n_steps},
                       {"render", render_in_step_ms / n_steps},
                       {"gt_projection_coverage", gt_ms / n_steps}}},
      {"collided_fraction", static_cast<double>(collisions) / full_steps},
      {"reset_ms", {{"mean", reset_mean},
                    {"p95", reset_ms[static_cast<size_t>(0.95 * (reset_ms.size() - 1))]},
                    {"max", reset_ms.back()}}}};
  std::printf("%s\n", out.dump(1).c_str());
}

}  // namespace

void add_bench_sim_command(CLI::App& app) {
  auto args = std::make_shared<BenchSimArgs>();
  auto* cmd = bench_command(app).add_subcommand(
      "sim", "Environment steps/s (noise, collision, render, GT, coverage) vs render-only; reset time");
  cmd->add_option("--scenes", args->scenes,
                  "a generated split folder or any folder of meshes (default: one procedural small home)");
  args->data.add_to(*cmd);
  args->camera.add_to(*cmd);
  cmd->add_option("--scene", args->scene, "one scene file");
  cmd->add_option("--envs", args->envs, "environments stepped together")->capture_default_str();
  cmd->add_option("--steps", args->steps, "measured steps (split into interleaved rounds)")->capture_default_str();
  cmd->add_option("--rounds", args->rounds, "full / render-only alternations")->capture_default_str();
  cmd->add_option("--threads", args->threads, "render + GT threads (0 = all cores)")->capture_default_str();
  cmd->add_option("--width", args->width, "image width")->capture_default_str();
  cmd->add_option("--height", args->height, "image height")->capture_default_str();
  cmd->add_option("--resets", args->resets, "episode resets timed")->capture_default_str();
  cmd->add_option("--seed", args->seed, "seed")->capture_default_str();
  cmd->add_flag("--no-ground-truth", args->no_ground_truth, "skip the GT projection and coverage");
  cmd->callback([args] { run_bench_sim(*args); });
}

}  // namespace ans::cli
