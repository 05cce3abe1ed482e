#pragma once
// What `ans agent`, `ans eval` and `ans explore` share: the agent stack's configuration for the server's camera,
// joining a server, and the learned agent (`--policy ans`: options here, construction in learned_setup.cpp, the
// only file of the program that needs LibTorch to be present).
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "agent/learned/ans_agent.h"
#include "agent/policies/agent_stack.h"
#include "agent/policies/planner_policy.h"
#include "common/error.h"
#include "common/log.h"
#include "dds/config.h"
#include "server/render/camera.h"
#include "server/service/worker_client.h"

namespace ans::cli {

// Servers render with the default camera (128 x 128, 90 deg HFOV, 1.25 m): the frame size the messages carry.
// camera: the server's (ServerStatus); a server that does not say has the default camera.
inline policies::AgentStackConfig agent_stack_config(int map_size, int max_steps, int threads,
                                                     const service::ServerInfo* server = nullptr) {
  policies::AgentStackConfig c;
  render::CameraConfig camera;
  if (server != nullptr && server->camera_height_m > 0.0 && server->camera_hfov_deg > 0.0) {
    camera.height_m = server->camera_height_m;
    camera.hfov_deg = server->camera_hfov_deg;
  }
  c.set_camera(camera.width, camera.height, camera.hfov_deg, camera.height_m);
  c.mapper.map_size = map_size;
  c.max_steps = max_steps;
  c.threads = threads;
  c.validate();
  return c;
}

// Shipped and trained weights saw the default camera (1.25 m, 90 deg): one line when the server's differs.
inline void warn_if_camera_differs(bool learned, const service::ServerInfo& server) {
  const render::CameraConfig d;
  if (!learned || server.camera_height_m <= 0.0) return;
  if (std::abs(server.camera_height_m - d.height_m) < 1e-3 && std::abs(server.camera_hfov_deg - d.hfov_deg) < 1e-3)
    return;
  log::warn("agent", "server ", server.name, "'s camera is ", server.camera_height_m, " m high with a ",
            server.camera_hfov_deg, " deg field of view; the learned weights were trained with ", d.height_m,
            " m and ", d.hfov_deg, " deg (depth is projected with the server's)");
}

// The options `ans agent` and `ans eval` share: episode length, the agent map, threads, how long to wait.
inline void add_agent_stack_options(CLI::App& cmd, int& steps, int& map_size, int& threads, int& wait_s) {
  cmd.add_option("--steps", steps, "steps per episode (at most the server's --max-steps)")->capture_default_str();
  cmd.add_option("--map-size", map_size, "agent map cells per side (5 cm)")->capture_default_str();
  cmd.add_option("--threads", threads, "agent threads, 0 = all cores")->capture_default_str();
  cmd.add_option("--wait", wait_s, "seconds to wait for a server")->capture_default_str();
}

// --pose-correction: how the classical perception (fbe, pointgoal, planner policies) places each depth projection.
inline void add_pose_correction_option(CLI::App& cmd, std::string& value) {
  cmd.add_option("--pose-correction", value,
                 "classical policies: odometry (dead reckoning, the paper's baselines) or scan-match (odometry "
                 "corrected by matching each depth projection against the map, agent/mapping/scan_match.h)")
      ->check(CLI::IsMember({"odometry", "scan-match"}))
      ->capture_default_str();
}
inline void apply_pose_correction(const std::string& value, const std::string& policy, mapping::MapperConfig& m) {
  require(value == "odometry" || policy != "ans",
          "--pose-correction scan-match is for the classical policies; --policy ans has its learned pose estimator "
          "(--no-pose-estimator for raw odometry)");
  m.scan_match.enabled = value == "scan-match";
}

// Waits for a server that suits `choice` (a name, the scenes needed), joins the one with the most free envs with
// all `envs` environments (never part of them: the run would silently be smaller than asked), trying again until
// `wait` (at least 10 s) is over; `info` gets its status. Throws ans::Error naming the domain and each server's
// reason and free envs.
inline std::vector<service::EnvId> join_server(service::WorkerClient& client, int domain, std::size_t envs,
                                               const service::ServerChoice& choice, service::ServerInfo& info,
                                               std::chrono::seconds wait) {
  require(client.wait_for_server(std::chrono::duration_cast<std::chrono::milliseconds>(wait)),
          "no ans server answered on DDS domain " + std::to_string(domain) + " within " +
              std::to_string(wait.count()) + " s");
  client.set_choice(choice);
  const auto join_wait = std::max<std::chrono::milliseconds>(wait, std::chrono::seconds(10));
  std::vector<service::EnvId> got = client.join(envs, join_wait, /*min_count=*/envs);
  const auto status = client.status(std::chrono::milliseconds(3000));
  require(status.has_value(), "server " + client.server() + " on domain " + std::to_string(domain) +
                                  " published no status in 3 s");
  info = *status;
  return got;
}

// `--server NAME`: the option `ans agent` and `ans eval` share.
inline void add_server_choice_option(CLI::App& cmd, std::string& server) {
  cmd.add_option("--server", server,
                 "join only the server of this --name (default: the one with the most free environments that "
                 "serves the scenes needed); after it is lost, wait for it to come back");
}

// `--policy ans`: the learned agent's options, shared by explore, eval and agent.
struct LearnedOptions {
  std::string arch = "small", weights, local = "network";
  std::string global_goals = "sample";  // eval: sample | mean (learned::GoalChoice)
  std::string expert_frame = "true";    // --train: true | estimate (learned::ExpertFrame)
  std::string mapper_input = "auto";    // rgb | depth (networks::MapperInput) | auto: the weights' slam.json
  bool no_pose_estimator = false;
  bool new_goal_when_reached = false;  // a deviation: a new decision when a goal is reached early (off = reference)
  bool pose_estimator_always = false;  // apply the correction even when slam_pose.json says it is not better
  // LibTorch intra-op threads. 1 by default: the renderer and the agent pool share the cores, and OpenMP's
  // spinning threads collapse when oversubscribed (docs/BENCHMARKS.md, learned agent: tiny 250 -> 11-44 frames/s
  // with 2 threads on a loaded 2-core machine).
  int torch_threads = 1;
  std::string precision = "auto";  // agent/networks/precision.h
  std::uint64_t seed = 1;  // initial random weights (when --weights has none)
  // --train: false = the global-policy training mode (`ans agent --train-mode global`): no step samples, no
  // supervision, the deterministic local policy; only the global decisions go to the trainer.
  bool step_samples = true;
  double stop_radius_m = 0.0;  // PointGoal, learned and classical: Stop within this of the goal by the estimate;
                               // 0 = the policy's own default (AnsConfig, PointGoalConfig)
  void add_to(CLI::App& cmd) {
    cmd.add_option("--arch", arch, "--policy ans: network sizes paper|small|tiny")
        ->check(CLI::IsMember({"paper", "small", "tiny"}))
        ->capture_default_str();
    cmd.add_option("--weights", weights,
                   "--policy ans: folder with slam.pt, global.pt, local.pt (missing = random), or the name of a "
                   "shipped model (models/NAME, e.g. ans-small)");
    cmd.add_option("--local", local, "--policy ans: local policy network|deterministic")
        ->check(CLI::IsMember({"network", "deterministic"}))
        ->capture_default_str();
    cmd.add_option("--mapper-input", mapper_input,
                   "--policy ans: the egocentric map from the mapper network on RGB (rgb, the reference) or the depth "
                   "frame's projection, with the pose estimator learning from consecutive projections (depth, a "
                   "deviation; must match the weights and the trainer's --mapper-input); auto: what the --weights "
                   "folder's slam.json says (rgb without weights)")
        ->check(CLI::IsMember({"auto", "rgb", "depth"}))
        ->capture_default_str();
    cmd.add_flag("--no-pose-estimator", no_pose_estimator, "--policy ans: raw odometry (the paper's ablation)");
    cmd.add_flag("--pose-estimator-always", pose_estimator_always,
                 "--policy ans: apply the pose correction even when the weights' slam_pose.json says the estimator "
                 "was no better than raw odometry (held-out pairs or recent training episodes; the reference always "
                 "applies it)");
    cmd.add_option("--global-goals", global_goals,
                   "--policy ans, eval: long-term goals drawn from the global policy (sample, as the reference), "
                   "its mean, or the closest frontier on the predicted map (frontier: the paper's ablation "
                   "'ANS w/o global policy'); point: PointGoal, the episode's goal replaces the global policy and "
                   "the agent stops within --stop-radius of it by its pose estimate (the paper's transfer)")
        ->check(CLI::IsMember({"sample", "mean", "frontier", "point"}))
        ->capture_default_str();
    cmd.add_option("--stop-radius", stop_radius_m,
                   "PointGoal (--policy pointgoal, or ans with --global-goals point): the agent stops once its pose "
                   "estimate is within this many metres of the goal; success is judged at 0.2 m from the true "
                   "position (default: 0.12 for ans, 0.2 for pointgoal, each chosen on a dev split)")
        ->check(CLI::Range(0.01, 2.0));
    cmd.add_option("--expert-frame", expert_frame,
                   "--policy ans --train: the imitation expert plans on the ground truth from the true pose (true, "
                   "the reference) or from the agent's estimated pose, the frame of the local policy's inputs "
                   "(estimate, a deviation)")
        ->check(CLI::IsMember({"true", "estimate"}))
        ->capture_default_str();
    cmd.add_flag("--new-goal-when-reached", new_goal_when_reached,
                 "--policy ans: a new global decision when the goal is reached before the next scheduled one "
                 "(default: the reference's fixed schedule; the agent turns in place meanwhile)");
    cmd.add_option("--torch-threads", torch_threads, "--policy ans: LibTorch threads (0 = all cores)")
        ->check(CLI::NonNegativeNumber)
        ->capture_default_str();
    cmd.add_option("--precision", precision,
                   "--policy ans: network math fp32|bf16|auto (auto = bf16 mixed precision on CPUs with AMX-BF16)")
        ->check(CLI::IsMember({"fp32", "bf16", "auto"}))
        ->capture_default_str();
  }
};

// The classical PointGoal policy's config from the shared options (--stop-radius).
inline policies::PointGoalConfig pointgoal_config(const LearnedOptions& o) {
  policies::PointGoalConfig c;
  if (o.stop_radius_m > 0.0) c.stop_radius_m = o.stop_radius_m;
  return c;
}

// The learned agent as the stack sees it: one object is the policy and the perception. The trainer link goes first
// when this is destroyed (its weights callback points at the agent).
struct LearnedAgent {
  std::unique_ptr<policies::Policy> policy;
  policies::Perception* perception = nullptr;
  learned::AnsAgent* ans = nullptr;
  std::shared_ptr<void> trainer;  // the trainer link and its sample adapter, when connected
};

// Sets up LibTorch (options.torch_threads, malloc) once and builds the agent for `envs` envs on maps of `map`.
// train: goals sampled from the global policy's Gaussian, else its mean. Throws ans::Error when built without
// LibTorch.
LearnedAgent make_learned_agent(const LearnedOptions& options, bool train, std::size_t envs,
                                const mapping::MapperConfig& map);
// Connects a learning worker to the trainer: the round's samples are published, broadcast weights applied at the
// next round.
void connect_trainer(LearnedAgent& agent, const dds::DdsConfig& config);
// The agent's time in network math so far (zeros without a learned agent).
learned::AnsTiming learned_timing(const LearnedAgent& agent);
// One line of trainer link counters for logs; "" when not connected.
std::string trainer_stats(const LearnedAgent& agent);

}  // namespace ans::cli
