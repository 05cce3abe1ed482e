#pragma once
// Runs exploration (or PointGoal) episodes in-process: a batch of simulator environments, one mapper state and one
// policy state per environment, stepping all environments together (one batched render per step). When an
// environment's episode ends, the next episode of the list starts in it. Records what the metrics and pictures
// need: coverage every log_every steps, true and estimated trajectories, long-term goals.
//
// Frames: the map frame is the episode start frame (mapping/mapper.h); the agent's pose estimate is dead-reckoned
// odometry, so T_map_agent = T_world_start^-1 * T_world_odom, and the map sits at T_world_start in the world.
#include <functional>
#include <span>
#include <string>
#include <vector>

#include "agent/mapping/mapper.h"
#include "agent/policies/policy.h"
#include "server/motion/model.h"
#include "server/sim/simulator.h"

namespace ans::policies {

struct ExploreConfig {
  sim::SimConfig sim;
  mapping::MapperConfig mapper;  // 480 x 480 cells (24 m) by default
  int log_every = 25;            // coverage curve interval (steps)
  int threads = 0;               // agent-side pool (mapping + policy per env); 0 = all hardware threads
  void validate() const;
};

struct EpisodeRecord {
  std::string episode_id, scene_id;
  double explorable_m2 = 0.0;
  int steps = 0, collisions = 0;
  bool stopped = false;                  // ended by a Stop action
  std::vector<int> curve_steps;          // 0, log_every, 2 log_every, ..., and the last step
  std::vector<double> curve_m2, curve_ratio;
  std::vector<Pose2> true_trajectory;       // world
  std::vector<Pose2> estimated_trajectory;  // world
  std::vector<Eigen::Vector2d> goals;       // world; long-term goals as chosen
  Pose2 T_world_map;                         // where the agent's map sits in the world
  // PointGoal: final distance to the goal (straight line, world) when a goal was given, else -1.
  double goal_distance_m = -1.0;
  double covered_m2() const { return curve_m2.empty() ? 0.0 : curve_m2.back(); }
  double coverage_ratio() const { return curve_ratio.empty() ? 0.0 : curve_ratio.back(); }
};

class Explorer {
 public:
  Explorer(const ExploreConfig& config, const motion::MotionModel& model, Policy& policy);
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
  const mapping::Mapper& mapper() const { return mapper_; }
  const mapping::MapState& map(size_t env) const { return maps_[env]; }
  const Policy& policy() const { return policy_; }
  const EpisodeRecord& record(size_t env) const { return live_[env]; }
  Pose2 T_map_agent(size_t env) const;
  const ExploreConfig& config() const { return config_; }

 private:
  struct Pool;
  void start(size_t env, const sim::EpisodeSpec& episode, size_t index);
  void after_observation(size_t env);  // map update + records; the policy's next action

  ExploreConfig config_;
  Policy& policy_;
  std::unique_ptr<Pool> pool_;
  std::unique_ptr<sim::Simulator> sim_;
  mapping::Mapper mapper_;
  std::vector<mapping::MapState> maps_;
  std::vector<EpisodeRecord> live_;
  std::vector<size_t> episode_index_;  // which input episode each env runs (SIZE_MAX: idle)
  std::vector<motion::Action> actions_;
  std::vector<Pose2> T_map_before_;
  StepHook step_hook_;
  EndHook end_hook_;
};

}  // namespace ans::policies
