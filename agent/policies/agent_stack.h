#pragma once
// The per-environment agent: mapper + policy driven by observations in the wire form (depth at millimetre
// resolution, odometry as floats: server/service/observation_codec.h), plus the episode records the metrics and
// pictures need. One code path for every runner: the in-process Explorer (next to the simulator) and the DDS agent
// workers and eval clients (agent/worker/) feed the same observations, so they take the same actions.
//
// Frames: the map frame is the episode start frame (mapping/mapper.h). The pose estimate is dead-reckoned from
// the odometry readings, T_map_agent(k) = T_map_agent(k-1) * odometry(k); the map sits at T_world_map (the true,
// possibly snapped, start pose) in the world.
//
// run_episodes() is the episode loop both runners share: all envs step together (one batched step a round), a
// finished episode hands its env to the next one of the list.
//
// A round (observe_all) runs in three stages, each over all of the round's envs at once: the Perception (pose
// estimate + map update: classical depth mapping with dead reckoning by default, or the learned Neural SLAM of
// agent/learned/, one network call for the batch), the per-env records, then Policy::act_batch (per-env act() in
// parallel by default, one network call for the learned policy).
#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "agent/mapping/mapper.h"
#include "agent/policies/policy.h"
#include "common/geometry.h"
#include "server/motion/action.h"

namespace ans::policies {

struct AgentStackConfig {
  mapping::MapperConfig mapper;  // its projection must match the camera (set_camera() below)
  int log_every = 25;            // coverage curve interval (steps)
  int max_steps = 1000;          // longest episode (sizes the records)
  int threads = 0;               // pool for per-env work (mapping + policy); 0 = all hardware threads
  void validate() const;
  // The mapper sees the simulator's camera (image size, FOV, mount height).
  void set_camera(int width, int height, double hfov_deg, double height_m);
};

// What an env reports after a reset (step 0) or a step.
struct AgentObservation {
  std::span<const float> depth_m;  // H x W z-depth at the wire's millimetre resolution, 0 = no return
  std::span<const std::uint8_t> rgb;  // H x W x 3 uint8, HWC, top row first (empty when the backend has none)
  int width = 0, height = 0;       // of depth_m / rgb
  Pose2 odometry;                  // reading of the last step (float resolution); ignored at step 0
  int step = 0;
  bool collided = false;
  bool done = false;
  // With done: the episode was cut off, not finished (a DDS backend lost its server); it is no result. The
  // reading is the previous one with no motion and no supervision.
  bool lost = false;
  // Supervision for training (when the backend was asked for it): the ground-truth egocentric projection, bit
  // packed (2 x V x V, observation_codec.h layout), and the true pose change, same frame as odometry. Only the
  // training samples carry it; never an input of the mapper or policy.
  bool has_supervision = false;
  std::span<const std::uint8_t> proj_bits;
  Pose2 true_change;
  // Ground truth, for the records (metrics and pictures) and the training reward only; never seen by the mapper
  // or policy.
  double covered_m2 = 0.0, coverage_ratio = 0.0;
  Pose2 T_world_agent;
};

struct EpisodeStart {
  std::string episode_id, scene_id;
  double explorable_m2 = 0.0;
  Pose2 T_world_map;                    // the true start pose (after snapping onto the navigable area)
  std::optional<Eigen::Vector2d> goal;  // PointGoal target, world
  std::uint64_t seed = 0;               // the policy's own randomness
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
  std::optional<Eigen::Vector2d> goal;       // PointGoal target (world), if any
  // PointGoal: final distance to the goal (straight line, world) when a goal was given, else -1.
  double goal_distance_m = -1.0;
  double path_length_m = 0.0;                // along the true trajectory
  int attempts = 1;                          // runs of this episode: > 1 when earlier runs were lost (retry_lost)
  bool left_map = false;                     // ended early: the agent reached the edge of its map
  double covered_m2() const { return curve_m2.empty() ? 0.0 : curve_m2.back(); }
  double coverage_ratio() const { return curve_ratio.empty() ? 0.0 : curve_ratio.back(); }
};

// Pose estimation + mapping for a round of observations, batched over the round's envs.
class Perception {
 public:
  virtual ~Perception() = default;
  virtual std::string_view name() const = 0;
  // Episode start on env; its map was just reset to the stack's map spec and its pose estimate to the origin.
  virtual void reset(std::size_t env, const EpisodeStart& episode) {}
  // For every k, obs[k] is env envs[k]'s observation (done ones included). T_map_agent[envs[k]] holds the previous
  // estimate (identity at step 0) and becomes the current one; maps[envs[k]] gets the observation aggregated.
  virtual void update(std::span<const std::size_t> envs, std::span<const AgentObservation> obs,
                      std::span<Pose2> T_map_agent, std::span<mapping::MapState> maps, const ParallelFor& parallel) = 0;
};

// The classical perception: dead-reckoned odometry, T_map_agent(k) = T_map_agent(k-1) * odometry(k), corrected by
// scan-to-map matching when the mapper's scan_match is enabled, and the depth mapper (projection of the depth
// image, element-wise max into the map). Per env, in parallel.
class DepthPerception final : public Perception {
 public:
  explicit DepthPerception(const mapping::Mapper& mapper) : mapper_(mapper) {}
  std::string_view name() const override { return "depth"; }
  void update(std::span<const std::size_t> envs, std::span<const AgentObservation> obs, std::span<Pose2> T_map_agent,
              std::span<mapping::MapState> maps, const ParallelFor& parallel) override;

 private:
  const mapping::Mapper& mapper_;
};

class AgentStack {
 public:
  // One env per policy env. perception: null = DepthPerception over the stack's mapper; else it must outlive the
  // stack and fill maps of the stack's map spec (mapper().map_spec()).
  AgentStack(const AgentStackConfig& config, Policy& policy, Perception* perception = nullptr);
  ~AgentStack();
  AgentStack(const AgentStack&) = delete;
  AgentStack& operator=(const AgentStack&) = delete;

  std::size_t size() const { return policy_.size(); }
  void start(std::size_t env, const EpisodeStart& episode);
  // Map update, records and (unless done) the next action: a round of one env.
  void observe(std::size_t env, const AgentObservation& obs);
  // One round over envs: observation(env) for each, then perception, records and act_batch, each batched.
  void observe_all(std::span<const std::size_t> envs, const std::function<AgentObservation(std::size_t)>& observation);
  void observe_round(std::span<const std::size_t> envs, std::span<const AgentObservation> obs);
  bool at_map_edge(const Pose2& T_map_agent) const;  // the next step could leave the map

  motion::Action action(std::size_t env) const { return actions_[env]; }
  const EpisodeRecord& record(std::size_t env) const { return records_[env]; }
  EpisodeRecord take_record(std::size_t env) { return std::move(records_[env]); }
  const mapping::MapState& map(std::size_t env) const { return maps_[env]; }
  const Pose2& T_map_agent(std::size_t env) const { return T_map_agent_[env]; }
  Pose2 T_world_estimate(std::size_t env) const { return records_[env].T_world_map * T_map_agent_[env]; }
  const mapping::Mapper& mapper() const { return mapper_; }
  const Policy& policy() const { return policy_; }
  const Perception& perception() const { return *perception_; }
  const AgentStackConfig& config() const { return config_; }
  const ParallelFor& parallel() const { return parallel_; }

 private:
  struct Pool;
  AgentStackConfig config_;
  Policy& policy_;
  std::unique_ptr<Pool> pool_;
  ParallelFor parallel_;
  mapping::Mapper mapper_;
  std::unique_ptr<Perception> own_perception_;
  Perception* perception_ = nullptr;
  // Round scratch (reserved for all envs: a round allocates nothing).
  std::vector<AgentObservation> round_obs_;
  std::vector<Pose2> T_before_;
  std::vector<std::size_t> act_envs_;
  std::vector<PolicyInput> act_in_;
  std::vector<motion::Action> act_out_;
  std::vector<mapping::MapState> maps_;
  std::vector<EpisodeRecord> records_;
  std::vector<motion::Action> actions_;
  std::vector<Pose2> T_map_agent_;
  std::vector<std::optional<Eigen::Vector2d>> goal_map_;  // goal in the map frame
};

// What run_episodes() steps: the in-process simulator, or environments on a DDS server.
class EnvBackend {
 public:
  virtual ~EnvBackend() = default;
  virtual std::size_t size() const = 0;  // environment slots (= the stack's envs)
  virtual std::size_t num_episodes() const = 0;
  // Starts episode `index` on env; its first observation is then observation(env).
  virtual EpisodeStart start(std::size_t env, std::size_t index) = 0;
  // Steps envs[k] with actions[k] (the envs with an episode in progress), one batch.
  virtual void step(std::span<const std::size_t> envs, std::span<const motion::Action> actions) = 0;
  // The latest observation of env; must be safe to call for different envs concurrently.
  virtual AgentObservation observation(std::size_t env) const = 0;
};

struct EpisodeHooks {
  std::function<void(std::size_t env)> on_step;  // after every step, each env with an episode in progress
  std::function<void(std::size_t env, const EpisodeRecord&)> on_episode_end;  // before the env is reused
  std::function<bool()> stop;  // checked every round: true abandons the episodes in progress and returns
  bool keep_records = true;    // false: return nothing (endless workers; records go to on_episode_end)
  // An episode cut off (AgentObservation::lost): its record so far, before the env is reused.
  std::function<void(std::size_t env, const EpisodeRecord&)> on_episode_lost;
  // Lost episodes are run again (before the episodes not started yet), so every episode gets a result; false: the
  // loop goes on with the next episode and a lost one has none.
  bool retry_lost = false;
};

// Runs every episode of the backend (stack.size() at a time); returns the records in episode order (those of
// finished episodes; abandoned ones stay default).
std::vector<EpisodeRecord> run_episodes(AgentStack& stack, EnvBackend& backend, const EpisodeHooks& hooks = {});

}  // namespace ans::policies
