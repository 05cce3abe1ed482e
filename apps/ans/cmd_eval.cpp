// `ans eval`: attaches to a running `ans server` as a worker of its own, runs named episodes of a split (the scene /
// episode index of DIR/episodes.json.gz, as the server's catalog names them) with the shared agent stack, and
// writes REPORT/metrics.json (Cov, %Cov, Succ, SPL, per episode and per size class), REPORT/episodes.csv,
// REPORT/maps/<episode>.png (Figure-4-style) and REPORT/index.html (self-contained). Several can run at once.
#include <algorithm>
#include <cctype>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <map>
#include <memory>
#include <string>

#include "agent/policies/agent_stack.h"
#include "agent/policies/planner_policy.h"
#include "agent/viz/figure.h"
#include "agent/worker/dds_envs.h"
#include "apps/ans/agent_setup.h"
#include "apps/ans/commands.h"
#include "apps/ans/dataset_options.h"
#include "apps/ans/dds_options.h"
#include "common/error.h"
#include "common/files.h"
#include "common/log.h"
#include "dds/shutdown.h"
#include "eval/report.h"
#include "server/service/episode_catalog.h"

namespace ans::cli {
namespace {

namespace fs = std::filesystem;

struct EvalArgs {
  std::string split = "val", scenes, report, policy = "fbe", server, pose_correction = "odometry";
  int episodes = 0, envs = 4, steps = 1000, map_size = 480, threads = 0, wait_s = 30;
  std::uint64_t seed = 1;
  DdsOptions dds;
  LearnedOptions learned;
  DatasetOptions data;
};

// What runs: the server's catalog (it loads the same files) and the named episodes, in order.
struct EvalPlan {
  service::EpisodeCatalog catalog;
  std::vector<std::pair<std::string, std::uint64_t>> names;  // (scene, episode index k)
  std::vector<service::NamedEpisode> named;
  std::string source;  // the split folder or the dataset file, for messages and the report
};

// A split folder: the k-th episode of every scene in turn (k = 0, 1, ...), as many as asked.
EvalPlan plan_split(const fs::path& scenes_dir, const EvalArgs& a, bool pointgoal) {
  EvalPlan p{service::EpisodeCatalog::load(scenes_dir, a.seed), {}, {}, scenes_dir.string()};
  const std::size_t wanted = a.episodes > 0 ? static_cast<std::size_t>(a.episodes) : p.catalog.scenes().size();
  for (std::size_t k = 0; p.named.size() < wanted; ++k) {
    const std::size_t before = p.named.size();
    for (const auto& s : p.catalog.scenes()) {
      if (p.named.size() >= wanted) break;
      if (pointgoal && k >= p.catalog.num_file_episodes(s.id)) continue;  // PointGoal needs the file's goals
      p.named.push_back(p.catalog.episode(s.id, k));
      p.names.emplace_back(s.id, k);
    }
    require(p.named.size() > before, "eval: " + scenes_dir.string() + "/episodes.json.gz has only " +
                                         std::to_string(p.named.size()) + " PointGoal episodes, " +
                                         std::to_string(wanted) + " asked");
  }
  return p;
}

// A habitat-layout dataset: its episodes in the file's order (--episodes N: the first N), loaded as `ans server
// --dataset` loads them, so both skip the same bad episodes and agree on each scene's episode index k.
EvalPlan plan_dataset(const EvalArgs& a, bool pointgoal) {
  sim::DatasetConfig dc = a.data.config("eval", a.seed);
  dc.max_episodes = pointgoal || a.episodes <= 0 ? 0 : static_cast<std::size_t>(a.episodes);
  sim::Dataset d = sim::load_habitat_dataset(dc);
  std::vector<std::pair<std::string, std::uint64_t>> order;
  std::vector<std::uint64_t> count(d.scenes.size(), 0);
  for (std::size_t si : d.scene_of) order.emplace_back(d.scenes[si].id, count[si]++);
  const std::size_t skipped = d.skipped.size();
  EvalPlan p{service::EpisodeCatalog::from_dataset(std::move(d), a.seed), {}, {}, a.data.dataset};
  const std::size_t wanted = a.episodes > 0 ? static_cast<std::size_t>(a.episodes) : order.size();
  for (const auto& [scene, k] : order) {
    if (p.named.size() >= wanted) break;
    service::NamedEpisode n = p.catalog.episode(scene, k);
    if (pointgoal && !n.spec.goal) continue;  // load_habitat_dataset named it (no goal) only with goals on
    p.named.push_back(std::move(n));
    p.names.emplace_back(scene, k);
  }
  require(!p.named.empty(), "eval: no episode of " + a.data.dataset + " can run" +
                                (pointgoal ? " with PointGoal (none has a goal)" : ""));
  std::printf("eval: %zu episodes of %s, %zu skipped\n", p.named.size(), a.data.dataset.c_str(), skipped);
  return p;
}

std::string file_name(std::string s) {
  for (char& c : s)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_' || c == '.')) c = '_';
  return s;
}

void run_eval(const EvalArgs& a) {
  require(a.envs >= 1 && a.steps >= 1, "eval: --envs and --steps must be >= 1");
  require(!a.report.empty(), "eval: --report DIR is required");
  const fs::path scenes_dir = a.scenes.empty() ? fs::path("data/scenes") / a.split : fs::path(a.scenes);
  dds::ShutdownSignal signals;
  const auto t0 = std::chrono::steady_clock::now();
  const bool pointgoal = a.policy == "pointgoal" || (a.policy == "ans" && a.learned.global_goals == "point");
  require(a.scenes.empty() || !a.data.given(), "eval: give --scenes DIR or --dataset FILE, not both");
  const EvalPlan plan = a.data.given() ? plan_dataset(a, pointgoal) : plan_split(scenes_dir, a, pointgoal);
  const service::EpisodeCatalog& catalog = plan.catalog;
  const std::vector<service::NamedEpisode>& named = plan.named;
  const std::vector<std::pair<std::string, std::uint64_t>>& names = plan.names;

  service::WorkerClient client(a.dds.config("ans-eval", "eval"));
  service::ServerInfo server;
  const std::size_t want_envs = std::min<std::size_t>(static_cast<std::size_t>(a.envs), named.size());
  service::ServerChoice choice;
  choice.name = a.server;
  choice.scenes = catalog.scene_ids();  // only a server that serves the whole split (also after a failover)
  const std::vector<service::EnvId> envs =
      join_server(client, a.dds.domain, want_envs, choice, server, std::chrono::seconds(a.wait_s));
  for (const auto& s : catalog.scenes())
    require(std::find(server.scenes.begin(), server.scenes.end(), s.id) != server.scenes.end(),
            "eval: scene " + s.id + " of " + plan.source + " is not served by " + server.name);
  std::printf("eval %s on %s: %zu episodes of %s on %zu envs, policy %s\n", client.id().c_str(), server.name.c_str(),
              named.size(), plan.source.c_str(), envs.size(), a.policy.c_str());
  std::fflush(stdout);

  policies::AgentStackConfig stack_config = agent_stack_config(a.map_size, a.steps, a.threads, &server);
  apply_pose_correction(a.pose_correction, a.policy, stack_config.mapper);
  warn_if_camera_differs(a.policy == "ans", server);
  LearnedAgent ans;  // --policy ans: deterministic global goals (the Gaussian's mean)
  if (a.policy == "ans")
    ans = make_learned_agent(a.learned, /*train=*/false, envs.size(), stack_config.mapper);
  const std::unique_ptr<policies::Policy> classical =
      ans.policy ? nullptr : policies::make_policy(a.policy, envs.size(), pointgoal_config(a.learned));
  policies::Policy& policy = ans.policy ? *ans.policy : *classical;
  policies::AgentStack stack(stack_config, policy, ans.perception);
  auto episode = [&](std::size_t i) {
    const service::NamedEpisode& n = named[i];
    worker::DdsEpisode e;
    e.scene = names[i].first;
    e.episode_id = names[i].second;
    e.start.episode_id = n.spec.id;
    e.start.scene_id = n.spec.scene->id();
    e.start.explorable_m2 = n.spec.scene->explorable({n.spec.T_world_start.x, n.spec.T_world_start.y}).area_m2;
    if (pointgoal) e.start.goal = n.spec.goal;
    e.start.seed = n.spec.seed;
    return e;
  };
  worker::DdsEnvsConfig dc;
  dc.max_steps = a.steps;
  dc.failover = true;  // a lost episode is run again on the next server (hooks.retry_lost)
  dc.stop = [] { return dds::ShutdownSignal::requested(); };
  worker::DdsEnvs backend(client, envs, episode, named.size(), dc);

  const fs::path out(a.report);
  fs::create_directories(out / "maps");
  std::map<std::string, std::size_t> index_of;
  for (std::size_t i = 0; i < named.size(); ++i) index_of[named[i].spec.id] = i;
  std::vector<std::string> pictures(named.size());
  std::size_t finished = 0;
  policies::EpisodeHooks hooks;
  hooks.stop = [] { return dds::ShutdownSignal::requested(); };
  hooks.retry_lost = true;
  std::vector<std::string> servers_used{server.name};
  hooks.on_episode_lost = [&](std::size_t, const policies::EpisodeRecord& r) {
    std::printf("[eval] %s lost after %d steps (its server was lost); it will be run again\n", r.episode_id.c_str(),
                r.steps);
    std::fflush(stdout);
  };
  hooks.on_episode_end = [&](std::size_t env, const policies::EpisodeRecord& r) {
    const std::size_t i = index_of.at(r.episode_id);
    const sim::SceneModel& scene = *named[i].spec.scene;
    viz::FigureInputs in;
    in.gt_obstacle = &scene.maps().obstacle;
    in.predicted = {&stack.map(env).obstacle, &stack.map(env).explored, r.T_world_map, 0.5f};
    in.true_trajectory = r.true_trajectory;
    in.estimated_trajectory = r.estimated_trajectory;
    in.goals = r.goals;
    const int cells = std::max(in.gt_obstacle->width(), in.gt_obstacle->height());
    in.pixels_per_cell = std::clamp(600 / std::max(1, cells), 1, 4);
    pictures[i] = file_name(r.episode_id) + ".png";
    viz::write_png(out / "maps" / pictures[i], viz::render_figure(in));
    ++finished;
    if (std::find(servers_used.begin(), servers_used.end(), client.server()) == servers_used.end())
      servers_used.push_back(client.server());
    std::printf("[eval] %zu/%zu %s: %d steps, Cov %.2f m2, %%Cov %.3f\n", finished, named.size(), r.episode_id.c_str(),
                r.steps, r.covered_m2(), r.coverage_ratio());
    std::fflush(stdout);
  };
  const std::vector<policies::EpisodeRecord> records = policies::run_episodes(stack, backend, hooks);
  require(!dds::ShutdownSignal::requested(), "eval: interrupted after " + std::to_string(finished) + " episodes");

  std::vector<eval::EpisodeMetrics> metrics;
  std::string csv = "episode_id,scene_id,size_class,steps,collisions,explorable_m2,cov_m2,pct_cov,success,spl\n";
  for (std::size_t i = 0; i < records.size(); ++i) {
    const sim::SceneEntry& entry = catalog.scene(names[i].first);
    eval::EpisodeMetrics m = eval::episode_metrics(records[i], *entry.model, entry.size_class, pointgoal,
                                                   named[i].geodesic_distance);
    m.picture = pictures[i];
    char line[512];
    std::snprintf(line, sizeof line, "%s,%s,%s,%d,%d,%.4f,%.4f,%.5f,%s,%.4f\n", m.episode_id.c_str(),
                  m.scene_id.c_str(), m.size_class.c_str(), m.steps, m.collisions, m.explorable_m2, m.cov_m2,
                  m.pct_cov, m.pointgoal ? (m.success ? "1" : "0") : "", m.spl);
    csv += line;
    metrics.push_back(std::move(m));
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  char date[32];
  const std::time_t now = std::time(nullptr);
  std::strftime(date, sizeof date, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&now));
  nlohmann::json summary = eval::summarize(metrics);
  nlohmann::json run = {{"server", server.name},       {"policy", a.policy}, {"scenes", plan.source},
                        {"episodes", metrics.size()},  {"steps", a.steps},   {"envs", envs.size()},
                        {"seed", a.seed},              {"date", date},       {"wall_seconds", seconds},
                        {"env_steps", backend.steps()}, {"servers", servers_used},
                        {"failovers", backend.failovers()},
                        {"retried_episodes", std::count_if(metrics.begin(), metrics.end(),
                                                           [](const eval::EpisodeMetrics& m) { return m.attempts > 1; })}};
  if (ans.ans != nullptr)
    run["learned"] = {{"arch", a.learned.arch}, {"local", a.learned.local}, {"weights", a.learned.weights},
                      {"pose_estimator", !a.learned.no_pose_estimator},
                      {"network_ms", learned_timing(ans).network_ms}};
  nlohmann::json j = {{"run", run}, {"overall", summary["overall"]}, {"per_size_class", summary["per_size_class"]},
                      {"episodes", nlohmann::json::array()}};
  for (const auto& m : metrics) j["episodes"].push_back(eval::to_json(m));
  write_json_file(out / "metrics.json", j, 1);
  write_text_file(out / "episodes.csv", csv);
  eval::ReportInfo info;
  info.title = "ans eval: " + a.policy + " on " + plan.source;
  info.run = run;
  eval::write_html_report(out, info, summary, metrics);
  const nlohmann::json& o = summary["overall"];
  std::printf("eval: %zu episodes, Cov %.2f m2, %%Cov %.3f", metrics.size(), o["cov_m2"].get<double>(),
              o["pct_cov"].get<double>());
  if (o.contains("succ")) std::printf(", Succ %.3f, SPL %.3f", o["succ"].get<double>(), o["spl"].get<double>());
  std::printf(" (%.1f s)\nwrote %s\n", seconds, (out / "index.html").c_str());
}

}  // namespace

void add_eval_command(CLI::App& app) {
  auto args = std::make_shared<EvalArgs>();
  auto* cmd = app.add_subcommand("eval", "Evaluate a policy on named episodes of a split through a running server");
  cmd->add_option("--split", args->split, "split name; scenes are data/scenes/<split> unless --scenes")
      ->capture_default_str();
  cmd->add_option("--scenes", args->scenes, "the split (or mesh) folder the server was started with");
  cmd->add_option("--episodes", args->episodes,
                  "episodes to run (k-th of every scene in turn; --dataset: the first N); 0 = one per scene (--dataset: "
                  "all)")
      ->capture_default_str();
  cmd->add_option("--policy", args->policy, "fbe|random|pointgoal|ans (the learned agent, see --arch)")
      ->check(CLI::IsMember({"fbe", "random", "pointgoal", "ans"}))
      ->capture_default_str();
  args->learned.add_to(*cmd);
  cmd->add_option("--report", args->report, "output folder (metrics.json, episodes.csv, maps/, index.html)")
      ->required();
  cmd->add_option("--envs", args->envs, "environments to ask the server for (at most 16)")->capture_default_str();
  cmd->add_option("--seed", args->seed, "the server's --seed (policy randomness follows the episode seeds)")
      ->capture_default_str();
  add_agent_stack_options(*cmd, args->steps, args->map_size, args->threads, args->wait_s);
  add_pose_correction_option(*cmd, args->pose_correction);
  add_server_choice_option(*cmd, args->server);
  args->dds.add_to(*cmd);
  args->data.add_to(*cmd);
  cmd->callback([args] { run_eval(*args); });
}

}  // namespace ans::cli
