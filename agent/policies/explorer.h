#pragma once
// Runs exploration (or PointGoal) episodes in-process: a batch of simulator environments, one mapper state and one
// policy state per environment, stepping all environments together (one batched render per step). When an
// environment's episode ends, the next episode of the list starts in it. Records what the metrics and pictures
// need: coverage every log_every steps, true and estimated trajectories, long-term goals.
//
// The agent side is AgentStack (agent_stack.h), fed the simulator's readings in the wire form, and the loop is
// run_episodes(): the DDS agent workers and eval clients run the same code, so they get the same metrics.
//
// Frames: the map frame is the episode start frame (mapping/mapper.h); the agent's pose estimate is dead-reckoned
// odometry, and the map sits at T_world_start in the world.
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "agent/mapping/mapper.h"
#include "agent/policies/agent_stack.h"
#include "agent/policies/policy.h"
#include "server/motion/model.h"
#include "server/sim/simulator.h"

namespace ans::policies {

struct ExploreConfig {
  sim::SimConfig sim;
  mapping::MapperConfig mapper;  // 480 x 480 cells (24 m) by default
  int log_every = 25;            // coverage curve interval (steps)
  int threads = 0;               // agent-side pool (mapping + policy per env); 0 = all hardware threads
  bool supervision = false;      // observations carry the ground-truth projection and true pose change (training)
  void validate() const;
};

class Explorer {
 public:
  // perception: null = the classical depth mapper with dead reckoning (AgentStack); else e.g. Neural SLAM.
  Explorer(const ExploreConfig& config, const motion::MotionModel& model, Policy& policy,
           Perception* perception = nullptr);
  ~Explorer();

  // Called after every step for every env with an episode in progress (video frames), and when an episode ends
  // (before its env is reused).
  using StepHook = std::function<void(const Explorer&, size_t env)>;
  using EndHook = std::function<void(const Explorer&, size_t env, const EpisodeRecord&)>;
  void on_step(StepHook hook) { step_hook_ = std::move(hook); }
  void on_episode_end(EndHook hook) { end_hook_ = std::move(hook); }

  // Runs every episode (policy.size() at a time); returns their records in the order of `episodes`.
  std::vector<EpisodeRecord> run(std::span<const sim::EpisodeSpec> episodes);

  const sim::Simulator& simulator() const { return *sim_; }
  const mapping::Mapper& mapper() const { return stack_->mapper(); }
  const mapping::MapState& map(size_t env) const { return stack_->map(env); }
  const Policy& policy() const { return stack_->policy(); }
  const EpisodeRecord& record(size_t env) const { return stack_->record(env); }
  Pose2 T_map_agent(size_t env) const { return stack_->T_map_agent(env); }
  const ExploreConfig& config() const { return config_; }
  const AgentStack& stack() const { return *stack_; }
  // Wall seconds spent in the simulator's steps (and their wire round trip) over all run() calls: the rest of a
  // run is the agent side (`ans bench agent`).
  double sim_seconds() const { return sim_seconds_; }

 private:
  class Backend;  // EnvBackend over the simulator (explorer.cpp)

  ExploreConfig config_;
  std::unique_ptr<sim::Simulator> sim_;
  std::unique_ptr<AgentStack> stack_;
  StepHook step_hook_;
  EndHook end_hook_;
  double sim_seconds_ = 0.0;
};

}  // namespace ans::policies
