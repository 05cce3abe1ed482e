// `ans explore`: runs exploration (FBE / random / the learned ANS agent) or PointGoal episodes in-process and writes
// metrics and pictures:
//   OUT/summary.json        Cov (m2) and %Cov overall and per size class, per-episode rows, the command
//   OUT/coverage_curve.csv  episode, scene, size class, step, Cov m2, %Cov (every 25 steps)
//   OUT/maps/<episode>.png  Figure-4-style maps; OUT/video/<episode>.avi with --video (RGB + map side by side)
#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "agent/policies/explorer.h"
#include "agent/policies/planner_policy.h"
#include "agent/viz/figure.h"
#include "agent/viz/image.h"
#include "apps/ans/agent_setup.h"
#include "apps/ans/commands.h"
#include "apps/ans/progress_line.h"
#include "common/error.h"
#include "common/files.h"
#include "common/log.h"
#include "server/nav/fast_marching.h"
#include "server/scene/loader.h"
#include "apps/ans/camera_options.h"
#include "apps/ans/dataset_options.h"
#include "server/sim/habitat_dataset.h"
#include "server/sim/scene_set.h"

namespace ans::cli {
namespace {

namespace fs = std::filesystem;

struct ExploreArgs {
  std::string scenes, scene, out, policy = "fbe", motion_model = "locobot", up_axis = "y";
  std::string pose_correction = "odometry";
  DatasetOptions data;  // habitat layout (server/sim/habitat_dataset.h)
  CameraOptions camera;
  bool strict = false;
  bool episodes_given = false;
  double unit_scale = 1.0;
  int episodes = 1, steps = 1000, threads = 0, envs = 0, map_size = 480;
  uint64_t seed = 1;
  double noise_multiplier = 1.0;
  bool video = false;
  LearnedOptions learned;
  std::string command_line;
};

std::string safe_name(std::string s) {
  for (char& c : s)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_' || c == '.')) c = '_';
  return s;
}

viz::Image episode_figure(const policies::Explorer& ex, size_t env, const policies::EpisodeRecord& r) {
  const sim::EnvState& s = ex.simulator().state(env);
  viz::FigureInputs in;
  in.gt_obstacle = &s.episode.scene->maps().obstacle;
  in.predicted = {&ex.map(env).obstacle, &ex.map(env).explored, r.T_world_map, 0.5f};
  in.true_trajectory = r.true_trajectory;
  in.estimated_trajectory = r.estimated_trajectory;
  in.goals = r.goals;
  const int cells = std::max(in.gt_obstacle->width(), in.gt_obstacle->height());
  in.pixels_per_cell = std::clamp(600 / std::max(1, cells), 1, 4);
  return viz::render_figure(in);
}

struct Totals {
  double cov_m2 = 0.0, ratio = 0.0, explorable_m2 = 0.0;
  int n = 0;
  void add(const policies::EpisodeRecord& r) {
    cov_m2 += r.covered_m2(), ratio += r.coverage_ratio(), explorable_m2 += r.explorable_m2, ++n;
  }
  nlohmann::json json() const {
    return {{"episodes", n},
            {"cov_m2", n ? cov_m2 / n : 0.0},
            {"pct_cov", n ? ratio / n : 0.0},
            {"explorable_m2", n ? explorable_m2 / n : 0.0}};
  }
};

void run_explore(const ExploreArgs& a) {
  require((a.scenes.empty() ? 0 : 1) + (a.scene.empty() ? 0 : 1) + (a.data.given() ? 1 : 0) == 1,
          "explore: give exactly one of --scenes DIR, --scene FILE or --dataset EPISODES.json.gz (with --scene-dir)");
  sim::DatasetConfig dc = a.data.config("explore", a.seed);
  require(a.episodes >= 1, "explore: --episodes must be >= 1");
  require(a.steps >= 1, "explore: --steps must be >= 1");
  require(a.threads >= 0 && a.envs >= 0, "explore: --threads and --envs must be >= 0");
  const auto t0 = std::chrono::steady_clock::now();
  const motion::MotionModel model = motion::MotionModel::resolve(a.motion_model);

  sim::SceneModelOptions scene_options;
  scene_options.load.up_axis = scene::parse_up_axis(a.up_axis);  // --scene files; generated folders are y-up
  scene_options.load.unit_scale = a.unit_scale;
  const bool pointgoal = a.policy == "pointgoal" || (a.policy == "ans" && a.learned.global_goals == "point");
  std::vector<sim::SceneEntry> scenes;
  std::vector<sim::EpisodeSpec> episodes;
  std::size_t skipped = 0;
  std::map<const sim::SceneModel*, std::size_t> floor_scene;  // --dataset: a floor's model -> its scene
  if (a.data.given()) {
    // habitat's layout: every episode of the split (or --episodes N of them) from its own start.
    dc.max_episodes = a.episodes_given ? static_cast<std::size_t>(a.episodes) : 0;
    dc.goals = pointgoal;
    sim::Dataset d = sim::load_habitat_dataset(dc, scene_options);
    // Each episode's model (the floor of its start) is named after its scene.
    for (std::size_t k = 0; k < d.episodes.size(); ++k)
      floor_scene[d.episodes[k].scene.get()] = d.scene_of[k];
    scenes = std::move(d.scenes);
    episodes = std::move(d.episodes);
    skipped = d.skipped.size();
    std::printf("explore: %zu episodes of %s over %zu scenes, %zu skipped\n", episodes.size(), a.data.dataset.c_str(),
                scenes.size(), skipped);
    std::fflush(stdout);
  } else {
    scenes = a.scenes.empty() ? sim::load_scene_file(a.scene, scene_options) : sim::load_scene_folder(a.scenes, scene_options);
    const fs::path episodes_file = a.scenes.empty() ? fs::path() : fs::path(a.scenes) / "episodes.json.gz";
    episodes = sim::make_episodes(scenes, a.episodes, a.seed, episodes_file, pointgoal);
  }
  std::map<const sim::SceneModel*, std::string> size_class, scene_id;
  for (const auto& s : scenes) size_class[s.model.get()] = s.size_class, scene_id[s.model.get()] = s.id;
  for (const auto& [floor_model, si] : floor_scene)
    size_class[floor_model] = scenes[si].size_class, scene_id[floor_model] = scenes[si].id;

  policies::ExploreConfig config;
  config.sim.max_steps = a.steps;
  config.sim.noise_multiplier = a.noise_multiplier;
  config.sim.render_threads = a.threads;
  a.camera.apply(config.sim.camera);  // the agent's mapper follows it (Explorer::set_camera)
  if (a.policy == "ans" && !a.camera.is_default())
    log::warn("explore", "the learned weights were trained with the default camera (1.25 m, 90 deg)");
  config.threads = a.threads;
  config.mapper.map_size = a.map_size;
  apply_pose_correction(a.pose_correction, a.policy, config.mapper);
  const size_t envs = std::min(episodes.size(), static_cast<size_t>(a.envs > 0 ? a.envs : 4));
  LearnedAgent ans;
  if (a.policy == "ans") ans = make_learned_agent(a.learned, /*train=*/false, envs, config.mapper);
  const std::unique_ptr<policies::Policy> classical =
      ans.policy ? nullptr : policies::make_policy(a.policy, envs, pointgoal_config(a.learned));
  policies::Policy& policy = ans.policy ? *ans.policy : *classical;
  policies::Explorer explorer(config, model, policy, ans.perception);

  const fs::path out(a.out);
  fs::create_directories(out / "maps");
  std::vector<std::unique_ptr<viz::VideoWriter>> videos(envs);
  size_t finished = 0;
  long long total_steps = 0;
  cli::ProgressLine progress;
  explorer.on_step([&](const policies::Explorer& ex, size_t env) {
    ++total_steps;
    if (a.video) {
      if (!videos[env]) {
        const std::string name = safe_name(ex.record(env).episode_id) + ".avi";
        videos[env] = std::make_unique<viz::VideoWriter>(out / "video" / name, 10.0);
      }
      const render::FrameBatch& f = ex.simulator().frames();
      viz::Image rgb(f.width(), f.height());
      std::copy(f.rgb(env).begin(), f.rgb(env).end(), rgb.rgb.begin());
      const viz::Image map = episode_figure(ex, env, ex.record(env));
      videos[env]->write(viz::hconcat(viz::resize_to_height(rgb, map.height), map));
    }
    if (env == 0 && progress.due()) {
      const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      char line[160];
      std::snprintf(line, sizeof line, "[explore] episodes %zu/%zu  step %4d/%d  %%Cov %.3f  %.0f env steps/s",
                    finished, episodes.size(), ex.simulator().state(0).step, a.steps,
                    ex.simulator().result(0).coverage_ratio, total_steps / s);
      progress.print(line);
    }
  });
  explorer.on_episode_end([&](const policies::Explorer& ex, size_t env, const policies::EpisodeRecord& r) {
    ++finished;
    viz::write_png(out / "maps" / (safe_name(r.episode_id) + ".png"), episode_figure(ex, env, r));
    videos[env].reset();  // closes the file; the env's next episode opens a new one
  });
  const auto run_start = std::chrono::steady_clock::now();
  const std::vector<policies::EpisodeRecord> records = explorer.run(episodes);
  const double run_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - run_start).count();
  progress.finish();

  // Metrics: per episode, overall and per size class (means over episodes, as the paper reports).
  Totals overall;
  std::map<std::string, Totals> per_class;
  nav::FastMarching fmm;  // geodesic start-goal distances for SPL
  double successes = 0.0, spl_sum = 0.0, pose_error_sum = 0.0;
  int pose_error_n = 0;
  nlohmann::json rows = nlohmann::json::array();
  std::string csv = "episode_id,scene_id,size_class,step,cov_m2,pct_cov\n";
  for (size_t k = 0; k < records.size(); ++k) {
    const policies::EpisodeRecord& r = records[k];
    const std::string& cls = size_class[episodes[k].scene.get()];
    const std::string& sid = scene_id[episodes[k].scene.get()];
    overall.add(r);
    per_class[cls].add(r);
    nlohmann::json row = {{"episode_id", r.episode_id}, {"scene_id", sid}, {"size_class", cls},
                          {"explorable_m2", r.explorable_m2}, {"cov_m2", r.covered_m2()},
                          {"pct_cov", r.coverage_ratio()}, {"steps", r.steps}, {"collisions", r.collisions},
                          {"goals", r.goals.size()}};
    if (r.left_map) row["left_map"] = true;  // ended at the edge of its map (agent/policies/agent_stack.h)
    // Where the agent thought it ended against where it did: the pose estimate's drift over the episode.
    if (!r.true_trajectory.empty() && r.estimated_trajectory.size() == r.true_trajectory.size()) {
      const Pose2 &t = r.true_trajectory.back(), &e = r.estimated_trajectory.back();
      const double error = std::hypot(t.x - e.x, t.y - e.y);
      row["pose_error_m"] = error;
      pose_error_sum += error, ++pose_error_n;
    }
    if (pointgoal && episodes[k].goal) {
      // Success: stopped within 0.2 m of the goal. SPL = success x geodesic / max(geodesic, path length).
      const nav::SceneMaps& maps = episodes[k].scene->maps();
      const Pose2& start = episodes[k].T_world_start;
      const double geodesic = nav::geodesic_distance(fmm, maps.spec, maps.navigable.data, {start.x, start.y},
                                                     *episodes[k].goal);
      double path = 0.0;
      for (size_t i = 1; i < r.true_trajectory.size(); ++i)
        path += std::hypot(r.true_trajectory[i].x - r.true_trajectory[i - 1].x,
                           r.true_trajectory[i].y - r.true_trajectory[i - 1].y);
      const bool success = r.stopped && r.goal_distance_m >= 0.0 && r.goal_distance_m <= 0.2;
      const double spl = success && std::isfinite(geodesic) ? geodesic / std::max(geodesic, path) : 0.0;
      successes += success;
      spl_sum += spl;
      row["success"] = success;
      row["spl"] = spl;
      row["geodesic_m"] = std::isfinite(geodesic) ? geodesic : -1.0;
      row["path_m"] = path;
      row["final_goal_distance_m"] = r.goal_distance_m;
    }
    rows.push_back(row);
    for (size_t i = 0; i < r.curve_steps.size(); ++i) {
      char line[256];
      std::snprintf(line, sizeof(line), "%s,%s,%s,%d,%.4f,%.5f\n", r.episode_id.c_str(), sid.c_str(),
                    cls.c_str(), r.curve_steps[i], r.curve_m2[i], r.curve_ratio[i]);
      csv += line;
    }
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  char date[32];
  const std::time_t now = std::time(nullptr);
  std::strftime(date, sizeof(date), "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&now));
  nlohmann::json summary = {{"command", a.command_line},
                            {"date", date},
                            {"policy", a.policy},
                            {"motion_model", model.name},
                            {"noise_multiplier", a.noise_multiplier},
                            {"steps", a.steps},
                            {"seed", a.seed},
                            {"scenes", scenes.size()},
                            {"overall", overall.json()},
                            {"per_size_class", nlohmann::json::object()},
                            {"episodes", rows},
                            {"wall_seconds", seconds},
                            {"env_steps_per_s", total_steps / seconds}};
  for (const auto& [cls, t] : per_class) summary["per_size_class"][cls] = t.json();
  if (pose_error_n > 0) summary["mean_pose_error_m"] = pose_error_sum / pose_error_n;
  summary["run_seconds"] = run_seconds;
  if (a.data.given())
    summary["dataset"] = {{"file", a.data.dataset}, {"scene_dir", a.data.scene_dir}, {"skipped", skipped}};
  summary["env_steps_per_s_running"] = total_steps / run_seconds;
  if (ans.ans != nullptr) {
    // Where the worker's time goes: network math vs the whole run (rendering, mapping, planning, bookkeeping).
    const learned::AnsTiming t = learned_timing(ans);
    summary["learned"] = {{"arch", a.learned.arch},
                          {"local", a.learned.local},
                          {"pose_estimator", !a.learned.no_pose_estimator},
                          {"weights", a.learned.weights},
                          {"torch_threads", a.learned.torch_threads},
                          {"network_ms", t.network_ms},
                          {"slam_ms", t.slam_ms},
                          {"global_ms", t.global_ms},
                          {"local_ms", t.local_ms},
                          {"agent_ms", t.agent_ms},
                          {"network_share", t.network_ms / (1000.0 * run_seconds)},
                          {"agent_share", t.agent_ms / (1000.0 * run_seconds)}};
    std::printf("learned agent (%s): %.1f frames/s, network math %.0f%% of the run, agent %.0f%%\n",
                a.learned.arch.c_str(), total_steps / run_seconds, 100.0 * t.network_ms / (1000.0 * run_seconds),
                100.0 * t.agent_ms / (1000.0 * run_seconds));
  }
  if (pointgoal)
    summary["pointgoal"] = {{"success", successes / records.size()}, {"spl", spl_sum / records.size()}};
  write_json_file(out / "summary.json", summary, 1);
  write_text_file(out / "coverage_curve.csv", csv);
  std::printf("%s: %zu episodes, %%Cov %.3f, Cov %.2f m2", a.policy.c_str(), records.size(),
              overall.json()["pct_cov"].get<double>(), overall.json()["cov_m2"].get<double>());
  for (const auto& [cls, t] : per_class)
    std::printf("; %s %%Cov %.3f Cov %.2f m2 (%d)", cls.c_str(), t.json()["pct_cov"].get<double>(),
                t.json()["cov_m2"].get<double>(), t.n);
  if (pointgoal) std::printf("; success %.3f SPL %.3f", successes / records.size(), spl_sum / records.size());
  if (pose_error_n > 0) std::printf("; pose error at the end %.3f m", pose_error_sum / pose_error_n);
  std::printf("\nwrote %s, %s, %s/\n", (out / "summary.json").c_str(), (out / "coverage_curve.csv").c_str(),
              (out / "maps").c_str());
}

}  // namespace

void add_explore_command(CLI::App& app) {
  auto args = std::make_shared<ExploreArgs>();
  auto* cmd = app.add_subcommand("explore", "Run exploration (fbe|random) or PointGoal episodes; write metrics, maps");
  cmd->add_option("--scenes", args->scenes, "a generated split folder with manifest.json (e.g. data/scenes/val), or any folder of meshes");
  cmd->add_option("--scene", args->scene, "one scene file (.glb, .obj, ...; see --up, --scale)");
  cmd->add_option("--up", args->up_axis, "the --scene file's up axis: y (glTF, habitat) or z")->capture_default_str();
  cmd->add_option("--scale", args->unit_scale, "the --scene file's units in metres")->capture_default_str();
  cmd->add_option("--policy", args->policy, "fbe|random|pointgoal|ans (the learned agent, see --arch)")
      ->check(CLI::IsMember({"fbe", "random", "pointgoal", "ans"}))
      ->capture_default_str();
  args->learned.add_to(*cmd);
  args->camera.add_to(*cmd);
  args->data.add_to(*cmd);
  cmd->add_option("--episodes", args->episodes, "episodes per scene; with --dataset the first N (default all)")
      ->capture_default_str()
      ->each([args](const std::string&) { args->episodes_given = true; });
  cmd->add_option("--steps", args->steps, "steps per episode")->capture_default_str();
  cmd->add_option("--out", args->out, "output folder")->required();
  cmd->add_option("--seed", args->seed, "seed of starts and noise")->capture_default_str();
  cmd->add_option("--noise-multiplier", args->noise_multiplier, "scales actuation and odometry noise; 0 = none")
      ->capture_default_str();
  cmd->add_option("--motion-model", args->motion_model, "motion model JSON file, or a built-in: locobot|ideal")
      ->capture_default_str();
  cmd->add_flag("--video", args->video, "also write OUT/video/<episode>.avi (RGB + map, MJPG)");
  cmd->add_option("--threads", args->threads, "render and agent threads, 0 = all cores")->capture_default_str();
  cmd->add_option("--envs", args->envs, "environments stepped together, 0 = min(episodes, 4)")->capture_default_str();
  cmd->add_option("--map-size", args->map_size, "agent map cells per side (5 cm; 480 = 24 m)")->capture_default_str();
  add_pose_correction_option(*cmd, args->pose_correction);
  cmd->callback([args] {
    // The run's own description, recorded in summary.json (docs quote it).
    ExploreArgs& a = *args;
    a.command_line = "ans explore " +
                     (a.data.given() ? "--dataset " + a.data.dataset + " --scene-dir " + a.data.scene_dir
                      : a.scenes.empty() ? "--scene " + a.scene
                                         : "--scenes " + a.scenes) +
                     " --policy " + a.policy + " --episodes " + std::to_string(a.episodes) + " --steps " +
                     std::to_string(a.steps) + " --out " + a.out + " --seed " + std::to_string(a.seed) +
                     " --noise-multiplier " + std::to_string(a.noise_multiplier) + " --motion-model " +
                     a.motion_model + (a.video ? " --video" : "") +
                     (a.policy == "ans" ? " --arch " + a.learned.arch + " --local " + a.learned.local +
                                              (a.learned.weights.empty() ? "" : " --weights " + a.learned.weights) +
                                              (a.learned.no_pose_estimator ? " --no-pose-estimator" : "") +
                                              " --torch-threads " + std::to_string(a.learned.torch_threads) +
                                              " --envs " + std::to_string(a.envs) + " --map-size " +
                                              std::to_string(a.map_size)
                                        : "");
    run_explore(a);
  });
}

}  // namespace ans::cli
