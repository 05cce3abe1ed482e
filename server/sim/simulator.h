#pragma once
// Batched environments: each step applies every environment's action (motion model sample with noise multiplier,
// sliding collision on the navigable grid, odometry reading), renders all views in one Renderer call, and computes
// the ground-truth egocentric projection, the true pose change and coverage. After reset() nothing allocates.
//
// Frames: the agent frame is x forward, y left, z up. T_world_agent is the true pose; T_world_odom is the pose
// integrated from the odometry readings (dead reckoning, starting at the true start pose).
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "common/geometry.h"
#include "common/rng.h"
#include "server/motion/action.h"
#include "server/motion/bound_model.h"
#include "server/motion/model.h"
#include "server/nav/projection.h"
#include "server/render/camera.h"
#include "server/render/frame_batch.h"
#include "server/render/renderer.h"
#include "server/nav/coverage.h"
#include "server/sim/scene_model.h"

namespace ans::sim {

struct SimConfig {
  render::CameraConfig camera;      // 128 x 128 RGB-D, 90 deg HFOV, 1.25 m above the floor
  nav::ProjectionConfig projection; // 2 x 64 x 64 patch, 5 cm cells, 3.2 m; sizes follow the camera
  int max_steps = 1000;             // done after this many steps (or on stop)
  double noise_multiplier = 1.0;    // scales actuation and odometry noise; 0 = exactly 0.25 m / 10 deg
  double seconds_per_step = 1.0;    // the motion model's time covariate (episode time)
  bool ground_truth = true;         // GT projection + coverage each step (needs depth: always rendered)
  int render_threads = 0;           // Renderer pool size; 0 = all hardware threads
  void validate() const;
};

// One episode: where it happens and how it is seeded. RNG = make_rng(seed, stream).
struct EpisodeSpec {
  std::shared_ptr<const SceneModel> scene;
  Pose2 T_world_start;
  std::optional<Eigen::Vector2d> goal;  // PointGoal target (world xy), if any
  std::string id;                       // for messages and outputs
  uint64_t seed = 0;
  uint64_t stream = 0;                  // e.g. the environment index
};

struct StepResult {
  Pose2 odometry;       // the sensor's pose change, in the previous (true) pose's frame
  Pose2 true_delta;     // the true pose change, same frame (the pose estimator's target)
  bool collided = false;
  bool done = false;
  int step = 0;                 // steps taken in the episode
  double new_covered_m2 = 0.0;  // the exploration reward is 0.02 x this
  double covered_m2 = 0.0;      // Cov
  double coverage_ratio = 0.0;  // %Cov (0..1)
};

// Everything one environment owns. Plain data; buffers are sized at the first reset.
struct EnvState {
  EpisodeSpec episode;
  const motion::BoundModel* model = nullptr;  // bound for this episode's scene (floor materials)
  motion::EpisodeState motion;
  Rng rng;
  Pose2 T_world_agent;  // true pose
  Pose2 T_world_odom;   // dead-reckoned odometry pose
  int step = 0;
  motion::Action previous_action = motion::Action::Stop;
  bool collided = false;
  bool done = true;     // true until the first reset
  nav::ExplorableRegion region;
  int32_t floor_material_code[1] = {-1};  // the motion model's floor_material covariate (StepContext span)
  nav::CoverageState coverage;
  std::vector<float> gt_patch;  // 2 x V x V (obstacle, explored)
  StepResult last;
};

class Simulator {
 public:
  Simulator(const SimConfig& config, const motion::MotionModel& model, size_t num_envs);
  ~Simulator();
  Simulator(const Simulator&) = delete;
  Simulator& operator=(const Simulator&) = delete;

  size_t size() const { return envs_.size(); }
  const SimConfig& config() const { return config_; }

  // Starts an episode in env i and renders its first observation. Throws ans::Error when the start pose is off the
  // scene's navigable area or the spec has no scene. Allocation happens here (first use of a scene or env) only.
  void reset(size_t i, const EpisodeSpec& episode);
  // Steps every environment by one action and renders all views in one batched call. Stop ends the episode; so does
  // max_steps. A done env ignores its action (its result keeps done = true) until it is reset. Throws ans::Error on
  // an action outside the set or an env that was never reset.
  void step(std::span<const motion::Action> actions);
  // Same, for actions that come from outside as integers (0 forward, 1 left, 2 right, 3 stop).
  void step_codes(std::span<const int> action_codes);
  // Steps only envs[k] with actions[k] (distinct indices, any order) and renders just those views in one batched
  // call; every other env is untouched (state, RNG, frames, results). For those envs the results equal step()'s.
  // Used by the DDS server, which steps one worker's environments when its batch arrives. last_timing() covers it.
  void step(std::span<const size_t> envs, std::span<const motion::Action> actions);
  // Same, and calls env_done(k) once envs[k]'s frame, result and ground truth are final, from the worker thread
  // that computed its ground truth (so the calls run in parallel, in any order; each may read only env envs[k]).
  // The DDS server encodes each observation there instead of in a serial pass after the step.
  using EnvDone = std::function<void(size_t k)>;
  void step(std::span<const size_t> envs, std::span<const motion::Action> actions, const EnvDone& env_done);

  const EnvState& state(size_t i) const { return *envs_[i]; }
  const StepResult& result(size_t i) const { return envs_[i]->last; }
  const render::FrameBatch& frames() const { return frames_; }  // slot i = env i's latest RGB-D
  std::span<const float> gt_projection(size_t i) const { return envs_[i]->gt_patch; }

  // Timing split of the last step() (for `ans bench sim`).
  struct Timing {
    double motion_ms = 0.0, render_ms = 0.0, ground_truth_ms = 0.0;
  };
  const Timing& last_timing() const { return timing_; }
  const render::Renderer& renderer() const { return *renderer_; }

 private:
  const motion::BoundModel* bound_for(const std::shared_ptr<const SceneModel>& scene);
  void apply_action(EnvState& env, motion::Action action);
  void observe();  // render all envs in one call, then GT + coverage per env
  // The same for a subset (rendered into a scratch batch); env_done as in step().
  void observe(std::span<const size_t> envs, const EnvDone* env_done = nullptr);
  void ground_truth(std::span<const size_t> envs, const EnvDone* env_done = nullptr);  // GT + coverage (empty = all)

  struct Pool;  // TBB arena for the per-env ground truth (kept out of this header)
  std::unique_ptr<Pool> pool_;
  SimConfig config_;
  motion::MotionModel model_;
  std::unique_ptr<render::Renderer> renderer_;
  std::unique_ptr<nav::DepthProjector> projector_;
  std::vector<std::unique_ptr<EnvState>> envs_;
  // One bound model per scene (the floor material levels differ between scenes).
  std::vector<std::pair<std::shared_ptr<const SceneModel>, std::unique_ptr<motion::BoundModel>>> bound_;
  render::FrameBatch frames_;
  render::FrameBatch single_;  // reset renders one view
  std::vector<render::View> views_;
  std::vector<motion::Action> codes_;  // step_codes() conversion buffer
  // Subset steps render into subset_frames_[n - 1] (made at the first subset of n envs), then copy into frames_.
  std::vector<std::unique_ptr<render::FrameBatch>> subset_frames_;
  std::vector<render::View> subset_views_;
  std::vector<uint8_t> in_subset_;  // duplicate check, one flag per env
  Timing timing_;
};

}  // namespace ans::sim
