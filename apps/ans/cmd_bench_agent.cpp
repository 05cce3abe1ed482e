// `ans bench agent`: env steps/s of the agent side alone (mapping, policy, planner, networks), of the simulator
// alone, and of the two together, from the same in-process run of each policy (issue 31), so their ratio is one
// number whatever the machine's load. The simulator's share is the time inside its batched steps; the agent's is
// the rest of the run. For every policy also the rate over the first and the last tenth of the episode (a cost
// that grows along the episode shows there).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "agent/policies/explorer.h"
#include "agent/policies/planner_policy.h"
#include "apps/ans/agent_setup.h"
#include "apps/ans/commands.h"
#include "common/error.h"
#include "common/log.h"
#include "server/scene/generator.h"
#include "server/sim/scene_set.h"

namespace ans::cli {
namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

struct BenchAgentArgs {
  std::string scenes, policies = "fbe,ans:small:depth:det,ans:small", weights;
  int envs = 4, steps = 500, map_size = 480, threads = 2;
  std::uint64_t seed = 1;
};

// "fbe" | "ans:ARCH[:depth][:det]" (depth: the depth projection as the map, no pose estimator; det: the planner's
// deterministic local policy instead of the network).
struct PolicySpec {
  std::string text, arch;
  bool learned = false, depth = false, deterministic = false;
};

PolicySpec parse_policy(const std::string& text) {
  PolicySpec p;
  p.text = text;
  if (text == "fbe") return p;
  std::vector<std::string> parts;
  std::stringstream ss(text);
  for (std::string part; std::getline(ss, part, ':');) parts.push_back(part);
  require(parts.size() >= 2 && parts[0] == "ans",
          "bench agent: policy '" + text + "' is not fbe or ans:ARCH[:depth][:det] (e.g. ans:small:depth:det)");
  p.learned = true;
  p.arch = parts[1];
  require(p.arch == "paper" || p.arch == "small" || p.arch == "tiny",
          "bench agent: policy '" + text + "': arch must be paper, small or tiny");
  for (std::size_t k = 2; k < parts.size(); ++k) {
    if (parts[k] == "depth") {
      p.depth = true;
    } else if (parts[k] == "det") {
      p.deterministic = true;
    } else {
      throw Error("bench agent: policy '" + text + "': '" + parts[k] + "' is not depth or det");
    }
  }
  return p;
}

nlohmann::json run_one(const BenchAgentArgs& a, const PolicySpec& p, const std::vector<sim::EpisodeSpec>& episodes) {
  policies::ExploreConfig config;
  config.sim.max_steps = a.steps;
  config.sim.render_threads = a.threads;
  config.threads = a.threads;
  config.mapper.map_size = a.map_size;
  const std::size_t envs = static_cast<std::size_t>(a.envs);
  LearnedAgent ans;
  std::string weights;
  if (p.learned) {
    LearnedOptions o;
    o.arch = p.arch;
    o.local = p.deterministic ? "deterministic" : "network";
    o.mapper_input = p.depth ? "depth" : "rgb";
    o.no_pose_estimator = p.depth;
    if (!a.weights.empty() && p.arch == "small") o.weights = a.weights;
    try {
      ans = make_learned_agent(o, /*train=*/false, envs, config.mapper);
    } catch (const Error& e) {
      if (o.weights.empty()) throw;
      // Weights of the other mapper input (slam.json): this policy runs on random ones instead.
      log::warn("bench agent", p.text, ": ", e.what(), "; random weights");
      o.weights.clear();
      ans = make_learned_agent(o, /*train=*/false, envs, config.mapper);
    }
    weights = o.weights.empty() ? "random" : o.weights;
  }
  const std::unique_ptr<policies::Policy> classical = ans.policy ? nullptr : policies::make_policy("fbe", envs);
  policies::Policy& policy = ans.policy ? *ans.policy : *classical;
  policies::Explorer explorer(config, motion::MotionModel::builtin("locobot"), policy, ans.perception);
  // Wall time of env 0's steps at the first and last tenth of its episode.
  const int tenth = std::max(1, a.steps / 10);
  Clock::time_point t_start, t_first_tenth, t_last_start, t_end;
  explorer.on_step([&](const policies::Explorer& x, std::size_t env) {
    if (env != 0) return;
    const int step = x.simulator().state(0).step;
    const auto now = Clock::now();
    if (step == 1) t_start = now;
    if (step == 1 + tenth) t_first_tenth = now;
    if (step == a.steps - tenth) t_last_start = now;
    if (step == a.steps) t_end = now;
  });
  const auto t0 = Clock::now();
  explorer.run(episodes);
  const double wall = seconds_since(t0);
  const double sim_s = explorer.sim_seconds(), agent_s = std::max(1e-9, wall - sim_s);
  const double steps = static_cast<double>(episodes.size()) * a.steps;
  const auto rate = [&](Clock::time_point from, Clock::time_point to) {
    const double s = std::chrono::duration<double>(to - from).count();
    return s > 0 ? tenth * static_cast<double>(envs) / s : 0.0;
  };
  const double first = rate(t_start, t_first_tenth), last = rate(t_last_start, t_end);
  nlohmann::json j = {{"policy", p.text},
                      {"weights", weights},
                      {"env_steps", steps},
                      {"wall_s", wall},
                      {"sim_s", sim_s},
                      {"agent_s", agent_s},
                      {"together_steps_per_s", steps / wall},
                      {"sim_alone_steps_per_s", steps / sim_s},
                      {"agent_alone_steps_per_s", steps / agent_s},
                      {"together_over_sim", sim_s / wall},
                      {"agent_over_sim_cost", agent_s / sim_s},
                      {"first_tenth_steps_per_s", first},
                      {"last_tenth_steps_per_s", last},
                      {"last_over_first", first > 0 ? last / first : 0.0}};
  std::fprintf(stderr, "bench agent: %-22s together %6.0f env steps/s, agent alone %6.0f, sim alone %6.0f (x%.2f), "
               "last tenth / first %.2f\n", p.text.c_str(), steps / wall, steps / agent_s, steps / sim_s,
               sim_s / wall, first > 0 ? last / first : 0.0);
  return j;
}

void run_bench_agent(const BenchAgentArgs& a) {
  require(a.envs >= 1 && a.envs <= 64, "bench agent: --envs must be in [1, 64]");
  require(a.steps >= 20, "bench agent: --steps must be >= 20");
  std::vector<PolicySpec> specs;
  std::stringstream ss(a.policies);
  for (std::string t; std::getline(ss, t, ',');)
    if (!t.empty()) specs.push_back(parse_policy(t));
  require(!specs.empty(), "bench agent: --policies names none");
  std::vector<sim::SceneEntry> scenes;
  if (!a.scenes.empty()) {
    scenes = sim::load_scene_folder(a.scenes);
  } else {
    // No data needed: a small and a large procedural home, built in-process.
    for (const auto size : {scene::SizeClass::Small, scene::SizeClass::Large}) {
      scene::GeneratorConfig g;
      g.size = size;
      scene::GeneratedScene gen = scene::generate_scene(g, a.seed, size == scene::SizeClass::Small ? "bench_small"
                                                                                                  : "bench_large");
      sim::SceneEntry e;
      e.id = gen.id;
      e.size_class = size == scene::SizeClass::Small ? "small" : "large";
      e.model = sim::SceneModel::build(std::move(gen.mesh));
      scenes.push_back(std::move(e));
    }
  }
  require(!scenes.empty(), "bench agent: no scenes");
  // One episode an env, over the scenes in turn: every policy runs the same starts.
  std::vector<sim::EpisodeSpec> all = sim::make_episodes(scenes, (a.envs + static_cast<int>(scenes.size()) - 1) /
                                                                     static_cast<int>(scenes.size()), a.seed);
  std::vector<sim::EpisodeSpec> episodes;
  for (std::size_t k = 0; k < static_cast<std::size_t>(a.envs); ++k) episodes.push_back(all[k % all.size()]);
  nlohmann::json runs = nlohmann::json::array();
  for (const PolicySpec& p : specs) runs.push_back(run_one(a, p, episodes));
  char date[32];
  const std::time_t now = std::time(nullptr);
  std::strftime(date, sizeof date, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&now));
  const nlohmann::json out = {{"bench", "agent"},   {"date", date},         {"envs", a.envs},
                              {"steps", a.steps},   {"map_size", a.map_size}, {"threads", a.threads},
                              {"scenes", scenes.size()}, {"runs", runs}};
  std::printf("%s\n", out.dump(1).c_str());
}

}  // namespace

void add_bench_agent_command(CLI::App& app) {
  auto args = std::make_shared<BenchAgentArgs>();
  auto* cmd = bench_command(app).add_subcommand(
      "agent", "Env steps/s of the agent side alone, the simulator alone and both together, per policy, one run");
  cmd->add_option("--scenes", args->scenes, "a generated split folder (default: a small and a large procedural home)");
  cmd->add_option("--policies", args->policies,
                  "comma-separated: fbe | ans:ARCH[:depth][:det] (ARCH paper|small|tiny; depth: the depth "
                  "projection as the map and raw odometry; det: the deterministic local policy)")
      ->capture_default_str();
  cmd->add_option("--weights", args->weights,
                  "weights for the small learned agent (folder or shipped name; default random)");
  cmd->add_option("--envs", args->envs, "environments stepped together")->capture_default_str();
  cmd->add_option("--steps", args->steps, "steps per episode (one episode an env)")->capture_default_str();
  cmd->add_option("--map-size", args->map_size, "agent map cells per side (480 train, 960 eval)")
      ->capture_default_str();
  cmd->add_option("--threads", args->threads, "render and agent threads (0 = all cores)")->capture_default_str();
  cmd->add_option("--seed", args->seed, "seed of scenes and starts")->capture_default_str();
  cmd->callback([args] { run_bench_agent(*args); });
}

}  // namespace ans::cli
