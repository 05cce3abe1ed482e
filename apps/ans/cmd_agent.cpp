// `ans agent`: a worker hosting the policy stack (mapper + FBE / random policy, or the learned ANS agent) for M
// environments of a running `ans server`: joins, runs episodes over DDS until stopped (SIGINT/SIGTERM or
// --episodes), logs progress. Episodes start at random navigable poses of random scenes of the server's pool (named
// by a seeded index). With --policy ans --train it is a learning worker: it asks the server for supervision, sends
// its samples to `ans trainer` and applies the weights the trainer broadcasts (agent/worker/trainer_link.h).
#include <chrono>
#include <cstdio>
#include <limits>
#include <memory>
#include <string>

#include "agent/policies/agent_stack.h"
#include "agent/policies/planner_policy.h"
#include "agent/worker/dds_envs.h"
#include "apps/ans/agent_setup.h"
#include "apps/ans/commands.h"
#include "apps/ans/dds_options.h"
#include "common/error.h"
#include "common/log.h"
#include "common/rng.h"
#include "dds/shutdown.h"

namespace ans::cli {
namespace {

struct AgentArgs {
  std::string policy = "fbe", server, pose_correction = "odometry";
  int envs = 4, steps = 1000, map_size = 480, threads = 0, wait_s = 30;
  std::size_t episodes = 0;  // 0 = until stopped
  std::uint64_t seed = 1;
  bool train = false;
  std::string train_mode = "all";  // all | global (the global-policy training mode)
  DdsOptions dds;
  LearnedOptions learned;
};

// Episode indices past any split file's: random starts (service/episode_catalog.h).
constexpr std::uint64_t kRandomEpisodeBase = 1ull << 32;

void run_agent(const AgentArgs& a) {
  require(a.envs >= 1, "agent: --envs must be >= 1");
  require(a.steps >= 1, "agent: --steps must be >= 1");
  require(!a.train || a.policy == "ans", "agent: --train needs --policy ans");
  const bool global_only = a.train_mode == "global";
  require(!global_only || a.train, "agent: --train-mode global needs --train");
  dds::ShutdownSignal signals;
  service::WorkerClient client(a.dds.config("ans-agent", "worker"));
  service::ServerInfo server;
  service::ServerChoice choice;
  choice.name = a.server;
  const std::vector<service::EnvId> envs = join_server(client, a.dds.domain, static_cast<std::size_t>(a.envs), choice,
                                                       server, std::chrono::seconds(a.wait_s));
  std::printf("agent %s joined %s: %zu envs [", client.id().c_str(), server.name.c_str(), envs.size());
  for (std::size_t k = 0; k < envs.size(); ++k) std::printf("%s%u", k ? " " : "", envs[k]);
  std::printf("]\n");
  std::fflush(stdout);
  require(!server.scenes.empty(), "agent: the server lists no scenes");

  policies::AgentStackConfig stack_config = agent_stack_config(a.map_size, a.steps, a.threads, &server);
  apply_pose_correction(a.pose_correction, a.policy, stack_config.mapper);
  warn_if_camera_differs(a.policy == "ans", server);
  LearnedAgent ans;
  if (a.policy == "ans") {
    LearnedOptions learned = a.learned;
    learned.step_samples = !global_only;
    if (global_only && learned.local != "deterministic")
      log::info("agent", "--train-mode global: the deterministic local policy acts (nothing trains the network)");
    ans = make_learned_agent(learned, a.train, envs.size(), stack_config.mapper);
    if (a.train) connect_trainer(ans, a.dds.config("ans-agent-trainer-link", "worker"));
  }
  const std::unique_ptr<policies::Policy> classical =
      ans.policy ? nullptr : policies::make_policy(a.policy, envs.size(), pointgoal_config(a.learned));
  policies::Policy& policy = ans.policy ? *ans.policy : *classical;
  policies::AgentStack stack(stack_config, policy, ans.perception);
  Rng rng = make_rng(a.seed, 0xA6E47);
  auto episode = [&](std::size_t index) {
    worker::DdsEpisode e;
    if (client.server() != server.name) {  // moved to another server (failover): its scenes
      if (auto st = client.status(std::chrono::milliseconds(3000))) server = *st;
      require(!server.scenes.empty(), "agent: server " + server.name + " lists no scenes");
    }
    e.scene = server.scenes[rng() % server.scenes.size()];
    e.episode_id = kRandomEpisodeBase + (rng() >> 24);
    e.start.episode_id = e.scene + ":" + std::to_string(e.episode_id);
    e.start.scene_id = e.scene;
    e.start.seed = a.seed + index;
    return e;
  };
  worker::DdsEnvsConfig dc;
  dc.max_steps = a.steps;
  dc.want_supervision = a.train && !global_only;  // the SLAM samples' ground truth (rewards need none)
  // A lost server costs the episodes in progress; the worker rejoins (its trainer link is another participant and
  // carries on).
  dc.failover = true;
  dc.stop = [] { return dds::ShutdownSignal::requested(); };
  const std::size_t total = a.episodes > 0 ? std::max<std::size_t>(a.episodes, envs.size())
                                           : std::numeric_limits<std::size_t>::max();
  worker::DdsEnvs backend(client, envs, episode, total, dc);

  using Clock = std::chrono::steady_clock;
  const auto t0 = Clock::now();
  auto last = t0;
  std::size_t finished = 0;
  double sum_ratio = 0.0;
  policies::EpisodeHooks hooks;
  hooks.keep_records = false;
  hooks.stop = [] { return dds::ShutdownSignal::requested(); };
  hooks.on_episode_end = [&](std::size_t, const policies::EpisodeRecord& r) {
    ++finished;
    sum_ratio += r.coverage_ratio();
    log::info("agent", "episode ", r.episode_id, ": ", r.steps, " steps, Cov ", r.covered_m2(), " m2, %Cov ",
              r.coverage_ratio(), " (", finished, " done)");
  };
  hooks.on_episode_lost = [&](std::size_t, const policies::EpisodeRecord& r) {
    log::info("agent", "episode ", r.episode_id, " lost after ", r.steps, " steps (its server was lost)");
  };
  hooks.on_step = [&](std::size_t env) {
    const auto now = Clock::now();
    if (env != 0 || now - last < std::chrono::seconds(5)) return;
    last = now;
    const double s = std::chrono::duration<double>(now - t0).count();
    log::info("agent", backend.steps(), " env steps (", static_cast<long long>(backend.steps() / s), "/s), ",
              finished, " episodes, last round trip ", static_cast<long long>(backend.last_round_trip_us()), " us",
              ans.ans ? ", network " + std::to_string(static_cast<int>(100.0 * learned_timing(ans).network_ms /
                                                                         (1000.0 * s))) + "% of the time"
                      : std::string());
    if (ans.trainer) log::info("agent", trainer_stats(ans));
  };
  policies::run_episodes(stack, backend, hooks);
  std::printf("agent %s: %zu episodes, mean %%Cov %.3f, %llu env steps, %zu lost in %zu failovers; leaving\n",
              client.id().c_str(), finished, finished ? sum_ratio / finished : 0.0,
              static_cast<unsigned long long>(backend.steps()), backend.lost_episodes(), backend.failovers());
  if (ans.trainer) std::printf("%s\n", trainer_stats(ans).c_str());
}

}  // namespace

void add_agent_command(CLI::App& app) {
  auto args = std::make_shared<AgentArgs>();
  auto* cmd = app.add_subcommand("agent", "Run a worker: the policy stack for M environments of an `ans server`");
  cmd->add_option("--policy", args->policy, "fbe|random|ans (the learned agent, see --arch)")
      ->check(CLI::IsMember({"fbe", "random", "ans"}))
      ->capture_default_str();
  cmd->add_flag("--train", args->train,
                "--policy ans: a learning worker (supervision from the server, samples to `ans trainer`, its "
                "weights applied; global goals sampled)");
  cmd->add_option("--train-mode", args->train_mode,
                  "--train: all (SLAM and imitation samples with frames, and global decisions) or global (the "
                  "global-policy training mode: only global decisions, no supervision, the deterministic local "
                  "policy; pair with `ans trainer --train-mode global`)")
      ->check(CLI::IsMember({"all", "global"}))
      ->capture_default_str();
  args->learned.add_to(*cmd);
  cmd->add_option("--envs", args->envs, "environments to ask for (M, at most 16)")->capture_default_str();
  cmd->add_option("--episodes", args->episodes, "stop after this many episodes; 0 = until SIGINT/SIGTERM")
      ->capture_default_str();
  cmd->add_option("--seed", args->seed, "seed of episode choice and policy randomness")->capture_default_str();
  add_agent_stack_options(*cmd, args->steps, args->map_size, args->threads, args->wait_s);
  add_pose_correction_option(*cmd, args->pose_correction);
  add_server_choice_option(*cmd, args->server);
  args->dds.add_to(*cmd);
  cmd->callback([args] { run_agent(*args); });
}

}  // namespace ans::cli
