#pragma once
// The learned agent of Active Neural SLAM (Chaplot et al. 2020) for the shared agent stack (policies/agent_stack.h):
// one object is both the stack's Perception (Neural SLAM: mapper on the RGB frame, pose = previous pose + odometry +
// learned correction, the egocentric prediction max-aggregated into the stack's MapState at the estimated pose)
// and its Policy (global policy every goal_interval_steps on the 8 x G x G map summary, FMM planner to the
// short-term goal, local policy network or the deterministic one). Every network runs once per round for all the
// round's envs. Plain C++ header; LibTorch lives in the .cpp files (pimpl).
//
// Use: AnsAgent agent(n, config, stack_config.mapper); AgentStack stack(stack_config, agent, &agent).
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include "agent/learned/sink.h"
#include "agent/mapping/mapper.h"
#include "agent/networks/arch.h"
#include "agent/planning/planner.h"
#include "agent/policies/agent_stack.h"
#include "agent/policies/policy.h"

namespace ans::learned {

enum class Mode { Train, Eval };  // Train: samples, goals always drawn from the Gaussian; Eval: no samples
enum class LocalMode { Network, Deterministic };
// How an eval-mode agent picks its long-term goal: drawn from the policy's Gaussian (the reference, which samples in
// eval too; reproducible: each env draws from its own episode-seeded Rng) or its mean (deterministic; an untrained
// policy's mean is a near-constant offset from the agent).
// Eval goals: Sample / Mean of the global policy's Gaussian, or Frontier = the paper's ablation "ANS w/o global
// policy": the FBE goal (closest frontier on the predicted map, agent/policies FbePolicy) replaces it.
// Point = the paper's transfer to PointGoal: the episode's goal (PolicyInput::goal) is the long-term goal at every
// step, no global policy; the agent stops once its pose estimate is within point_stop_radius_m of the goal.
enum class GoalChoice { Sample, Mean, Frontier, Point };
// Where the imitation expert stands (expert.h): True = the reference (ground truth placed and planned from the true
// pose); Estimate = a deviation: the same ground-truth projections placed and planned from the agent's ESTIMATED
// pose, the frame of the local policy's inputs, so a drifting estimate does not turn labels against the inputs.
enum class ExpertFrame { True, Estimate };

struct AnsConfig {
  std::string arch = "small";      // networks::Arch::by_name: paper | small | tiny
  Mode mode = Mode::Eval;
  LocalMode local = LocalMode::Network;
  GoalChoice eval_goals = GoalChoice::Sample;  // Mode::Eval only; Train always samples
  // A new global decision as soon as the planner says the (reachable) long-term goal is reached, rather than turning
  // in place until the next scheduled decision. Off by default = the reference's fixed schedule; on is a deviation
  // that measured no gain once goals are sampled (docs/LEARNING.md "Agent", docs/BENCHMARKS.md).
  bool new_goal_when_reached = false;
  ExpertFrame expert_frame = ExpertFrame::True;  // Mode::Train with supervision only
  // Rgb: the mapper network (the reference); Depth: the depth projection is the egocentric map (networks/arch.h).
  // Weights carry theirs in slam.json; load_weights_dir refuses a mismatch.
  networks::MapperInput mapper_input = networks::MapperInput::Rgb;
  bool pose_estimator = true;      // false: the ablation "w/o pose estimation" (raw odometry)
  // load_weights_dir: when the folder's slam_pose.json (written by the trainer) says the estimator's held-out pose
  // MSE, or its recent training episodes' end-of-episode error, was not below raw odometry's, use raw odometry
  // (logged). A deviation: the reference always applies the
  // correction. Weights without that file, blobs from the trainer, and false here keep the reference behaviour.
  bool pose_if_better = true;
  int goal_interval_steps = 25;    // a global decision every this many steps
  // GoalChoice::Point: Stop within this of the goal (by the pose estimate). Under success's 0.2 m: stopping at
  // 0.2 by the estimate ends half the near misses just outside (docs/RESULTS.md "PointGoal", dev split val seed 77:
  // success 0.929 / 0.964 / 1.000 / 1.000 at 0.2 / 0.15 / 0.12 / 0.1; Hard-Dist best at 0.12).
  double point_stop_radius_m = 0.12;
  double reward_per_m2 = 0.02;     // global reward = this x newly covered ground-truth m2
  // Mode::Train: build a StepSample per env step (the SLAM and imitation samples, frames included). false: the
  // global-policy training mode (docs/LEARNING.md "Training modes"): only the global decisions go to the sink.
  bool step_samples = true;
  std::uint64_t seed = 1;          // initial (random) weights
  planning::PlannerConfig planner;
  void validate() const;
};

Mode parse_mode(std::string_view s);             // "train" | "eval"
LocalMode parse_local_mode(std::string_view s);  // "network" | "deterministic"
GoalChoice parse_goal_choice(std::string_view s);  // "sample" | "mean" | "frontier" | "point"
ExpertFrame parse_expert_frame(std::string_view s);  // "true" | "estimate"

// Per-episode / per-run timing of the agent side (for benchmarks and EpisodeSummary).
struct AnsTiming {
  double network_ms = 0.0;  // in network math (forward passes, tensor copies): slam + global + local
  double slam_ms = 0.0, global_ms = 0.0, local_ms = 0.0;
  double agent_ms = 0.0;    // in the agent's rounds (network + aggregation + planning)
  double expert_ms = 0.0;   // part of agent_ms: the ground-truth map and expert planning (training only)
  std::uint64_t rounds = 0, env_steps = 0;
  std::uint64_t early_decisions = 0;  // decisions taken because the goal was reached (new_goal_when_reached)
};

class AnsAgent final : public policies::Policy, public policies::Perception {
 public:
  // map: the stack's mapper config (map size and cell size; the camera is not used).
  AnsAgent(std::size_t num_envs, const AnsConfig& config, const mapping::MapperConfig& map);
  ~AnsAgent() override;

  std::string_view name() const override { return "ans"; }
  // Policy
  void reset(std::size_t env, const nav::GridSpec& map, std::uint64_t seed) override;
  void observe(std::size_t env, const Pose2& T_map_before, const Pose2& T_map_after, motion::Action action) override;
  motion::Action act(std::size_t env, const policies::PolicyInput& in) override;  // a round of one env
  void act_batch(std::span<const std::size_t> envs, std::span<const policies::PolicyInput> in,
                 std::span<motion::Action> out, const policies::ParallelFor& parallel) override;
  std::optional<Eigen::Vector2d> long_term_goal(std::size_t env) const override;
  // Perception
  void reset(std::size_t env, const policies::EpisodeStart& episode) override;
  void update(std::span<const std::size_t> envs, std::span<const policies::AgentObservation> obs,
              std::span<Pose2> T_map_agent, std::span<mapping::MapState> maps,
              const policies::ParallelFor& parallel) override;

  // Training samples of every round go here (null: none are built). Not owned.
  void set_sink(SampleSink* sink);
  // New weights for "slam" | "global" | "local" (a networks::weights_to_bytes blob). Thread-safe, callable from any
  // thread: deserialised here, swapped in at the start of the next round. A bad blob or unknown model is logged
  // (one line) and the current weights stay. Returns whether the blob was accepted.
  bool apply_weights(const std::string& model, std::uint64_t version, const std::string& bytes);
  // Reads DIR/slam.pt, DIR/global.pt, DIR/local.pt (networks::save_weights format); a missing file keeps the
  // current weights (logged). Throws ans::Error on a file that does not fit the arch.
  void load_weights_dir(const std::string& dir);
  // Whether the pose estimator's correction is applied (pose_estimator, and not turned off by load_weights_dir).
  bool pose_correction_used() const;
  void save_weights_dir(const std::string& dir) const;
  std::string weights_bytes(const std::string& model) const;  // the current weights as a blob
  std::uint64_t weights_version(const std::string& model) const;  // of the weights in use

  const AnsConfig& config() const;
  int frame_size() const;     // S of the networks (frames are box-downscaled to it)
  int vision_range() const;   // V of the egocentric prediction
  int global_size() const;    // G
  // The last egocentric prediction of env (2 x V x V, obstacle then explored), for pictures and tests.
  std::span<const float> prediction(std::size_t env) const;
  const AnsTiming& timing() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace ans::learned
