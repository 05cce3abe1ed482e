#include "server/sim/simulator.h"

#include <algorithm>
#include <chrono>
#include <cstring>
#include <string>

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "common/error.h"
#include "common/log.h"

namespace ans::sim {

namespace {
using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}
}  // namespace

struct Simulator::Pool {
  explicit Pool(int threads) : arena(threads > 0 ? threads : tbb::task_arena::automatic) {}
  tbb::task_arena arena;
};

void SimConfig::validate() const {
  camera.validate();
  require(max_steps >= 1, "sim config: max_steps must be >= 1");
  require(noise_multiplier >= 0.0, "sim config: noise_multiplier must be >= 0");
  require(seconds_per_step > 0.0, "sim config: seconds_per_step must be > 0");
  require(render_threads >= 0, "sim config: render_threads must be >= 0");
  nav::ProjectionConfig p = projection;
  p.width = camera.width;
  p.height = camera.height;
  p.hfov_deg = camera.hfov_deg;
  p.camera_height_m = camera.height_m;
  p.validate();
  require(camera.pitch_deg == 0.0 || !ground_truth, "sim config: the ground-truth projection needs pitch_deg = 0");
}

Simulator::Simulator(const SimConfig& config, const motion::MotionModel& model, size_t num_envs)
    : config_(config), model_(model) {
  config_.validate();
  model_.validate();
  require(num_envs >= 1, "simulator: need at least one environment");
  // The projection follows the camera (one source of truth for image size, FOV and mount height).
  config_.projection.width = config_.camera.width;
  config_.projection.height = config_.camera.height;
  config_.projection.hfov_deg = config_.camera.hfov_deg;
  config_.projection.camera_height_m = config_.camera.height_m;
  pool_ = std::make_unique<Pool>(config_.render_threads);
  renderer_ = std::make_unique<render::Renderer>(config_.camera, config_.render_threads);
  projector_ = std::make_unique<nav::DepthProjector>(config_.projection);
  envs_.reserve(num_envs);
  for (size_t i = 0; i < num_envs; ++i) {
    envs_.push_back(std::make_unique<EnvState>());
    envs_.back()->gt_patch.assign(static_cast<size_t>(2 * config_.projection.patch_cells()), 0.0f);
  }
  frames_.resize(num_envs, config_.camera);
  single_.resize(1, config_.camera);
  views_.resize(num_envs);
  codes_.resize(num_envs);
  subset_frames_.resize(num_envs);
  subset_views_.reserve(num_envs);
  in_subset_.assign(num_envs, 0);
}

Simulator::~Simulator() = default;

const motion::BoundModel* Simulator::bound_for(const std::shared_ptr<const SceneModel>& scene_ptr) {
  for (const auto& [key, bound] : bound_)
    if (key == scene_ptr) return bound.get();
  const SceneModel& scene = *scene_ptr;
  motion::CovariateSchema schema;
  motion::CovariateSchema::Categorical floor{"floor_material", {}};
  for (const scene::Material& m : scene.mesh().materials) floor.levels.push_back(m.name);
  schema.categorical.push_back(std::move(floor));
  motion::BindOptions options;
  options.noise_multiplier = config_.noise_multiplier;
  options.allow_missing_covariates = true;  // effects on covariates a simulator cannot know are disabled (warned)
  bound_.emplace_back(scene_ptr, std::make_unique<motion::BoundModel>(model_.bind(schema, options)));
  return bound_.back().second.get();
}

void Simulator::reset(size_t i, const EpisodeSpec& episode) {
  require(i < envs_.size(), "simulator: env " + std::to_string(i) + " out of range");
  require(episode.scene != nullptr, "simulator: episode " + episode.id + " has no scene");
  EnvState& env = *envs_[i];
  const SceneModel& scene = *episode.scene;
  // Throws naming the scene when the start is off the navigable area (beyond the 0.1 m snap for eroded borders).
  env.region = scene.explorable({episode.T_world_start.x, episode.T_world_start.y});
  Pose2 start = episode.T_world_start;
  if (!scene.collision().free(start.x, start.y)) {
    const Eigen::Vector2i c = scene.maps().navigable_cell_near({start.x, start.y});
    const Eigen::Vector2d p = scene.spec().center_of(c.x(), c.y());
    log::debug("sim", "episode ", episode.id, ": start snapped by ", (p - Eigen::Vector2d(start.x, start.y)).norm(),
               " m onto the navigable area");
    start.x = p.x();
    start.y = p.y();
  }
  env.episode = episode;
  env.episode.T_world_start = start;
  env.model = bound_for(episode.scene);
  env.rng = make_rng(episode.seed, episode.stream);
  env.motion = motion::EpisodeState{};
  env.model->reset_episode(env.motion, env.rng);
  env.T_world_agent = start;
  env.T_world_odom = start;
  env.step = 0;
  env.previous_action = motion::Action::Stop;
  env.collided = false;
  env.done = false;
  nav::reset_coverage(env.coverage, scene.maps(), {start.x, start.y});
  env.last = StepResult{};

  const render::View view(&scene.render_scene(), start, scene.floor_z());
  renderer_->render(std::span<const render::View>(&view, 1), single_);
  std::memcpy(frames_.rgb(i).data(), single_.rgb(0).data(), single_.rgb(0).size_bytes());
  std::memcpy(frames_.depth(i).data(), single_.depth(0).data(), single_.depth(0).size_bytes());
  if (config_.ground_truth) {
    projector_->project(frames_.depth(i), env.gt_patch);
    const int v = config_.projection.vision_range;
    env.last.new_covered_m2 = nav::update_coverage(
        env.coverage, scene.maps(), std::span<const float>(env.gt_patch).subspan(static_cast<size_t>(v) * v), v,
        config_.projection.cell_m, env.T_world_agent);
    env.last.covered_m2 = env.coverage.covered_m2();
    env.last.coverage_ratio = env.coverage.covered_fraction();
  }
}

void Simulator::apply_action(EnvState& env, motion::Action action) {
  const SceneModel& scene = *env.episode.scene;
  StepResult& r = env.last;
  const Pose2 before = env.T_world_agent;
  r.new_covered_m2 = 0.0;
  if (action == motion::Action::Stop) {
    r.odometry = Pose2{};
    r.true_delta = Pose2{};
    r.collided = false;
    env.collided = false;
    env.done = true;
  } else {
    env.floor_material_code[0] = scene.floor_material_at(before.x, before.y);
    motion::StepContext ctx;
    ctx.action = action;
    ctx.previous_action = env.previous_action;
    ctx.heading_rad = before.theta;
    ctx.time_s = env.step * config_.seconds_per_step;
    ctx.collided = false;  // not known before the move
    ctx.categorical_codes = std::span<const int32_t>(env.floor_material_code, 1);
    const Pose2 attempted = env.model->sample_actuation(ctx, env.motion, env.rng);
    // The attempted translation in the world, then sliding along obstacles.
    const double c = std::cos(before.theta), s = std::sin(before.theta);
    const Eigen::Vector2d d(c * attempted.x - s * attempted.y, s * attempted.x + c * attempted.y);
    const SlideResult slide = scene.collision().slide({before.x, before.y}, d);
    env.T_world_agent = Pose2{slide.position.x(), slide.position.y(), wrap_angle(before.theta + attempted.theta)};
    r.true_delta = before.between(env.T_world_agent);
    r.collided = slide.collided;
    env.collided = slide.collided;
    ctx.collided = slide.collided;
    r.odometry = env.model->sample_odometry(ctx, r.true_delta, env.motion, env.rng);
    env.T_world_odom = env.T_world_odom * r.odometry;
  }
  env.previous_action = action;
  ++env.step;
  if (env.step >= config_.max_steps) env.done = true;
  r.step = env.step;
  r.done = env.done;
}

// The step path checks with `if` so that no message string is built (allocated) unless something is wrong.
void Simulator::step_codes(std::span<const int> action_codes) {
  if (action_codes.size() != envs_.size())
    throw Error("simulator: got " + std::to_string(action_codes.size()) + " actions for " +
                std::to_string(envs_.size()) + " envs");
  for (size_t i = 0; i < action_codes.size(); ++i) {
    if (action_codes[i] < 0 || action_codes[i] > static_cast<int>(motion::Action::Stop))
      throw Error("simulator: env " + std::to_string(i) + ": action " + std::to_string(action_codes[i]) +
                  " is not one of 0 forward, 1 turn_left, 2 turn_right, 3 stop");
    codes_[i] = static_cast<motion::Action>(action_codes[i]);
  }
  step(codes_);
}

void Simulator::step(std::span<const motion::Action> actions) {
  if (actions.size() != envs_.size())
    throw Error("simulator: got " + std::to_string(actions.size()) + " actions for " + std::to_string(envs_.size()) +
                " envs");
  for (size_t i = 0; i < actions.size(); ++i) {
    const int code = static_cast<int>(actions[i]);
    if (code < 0 || code > static_cast<int>(motion::Action::Stop))
      throw Error("simulator: env " + std::to_string(i) + ": action code " + std::to_string(code) +
                  " is outside the set");
    if (envs_[i]->episode.scene == nullptr)
      throw Error("simulator: env " + std::to_string(i) + " was never reset");
  }
  const auto t0 = Clock::now();
  for (size_t i = 0; i < actions.size(); ++i)
    if (!envs_[i]->done) apply_action(*envs_[i], actions[i]);
  timing_.motion_ms = ms_since(t0);
  observe();
}

void Simulator::step(std::span<const size_t> envs, std::span<const motion::Action> actions) {
  step(envs, actions, EnvDone{});
}

void Simulator::step(std::span<const size_t> envs, std::span<const motion::Action> actions, const EnvDone& env_done) {
  if (envs.size() != actions.size())
    throw Error("simulator: got " + std::to_string(actions.size()) + " actions for " + std::to_string(envs.size()) +
                " listed envs");
  if (envs.empty()) return;
  for (size_t k = 0; k < envs.size(); ++k) {
    const size_t i = envs[k];
    if (i >= envs_.size() || in_subset_[i]) {
      for (size_t j = 0; j < k; ++j) in_subset_[envs[j]] = 0;
      throw Error("simulator: env " + std::to_string(i) +
                  (i >= envs_.size() ? " out of range" : " listed twice in one step"));
    }
    in_subset_[i] = 1;
  }
  for (size_t i : envs) in_subset_[i] = 0;
  for (size_t k = 0; k < envs.size(); ++k) {
    const int code = static_cast<int>(actions[k]);
    if (code < 0 || code > static_cast<int>(motion::Action::Stop))
      throw Error("simulator: env " + std::to_string(envs[k]) + ": action code " + std::to_string(code) +
                  " is outside the set");
    if (envs_[envs[k]]->episode.scene == nullptr)
      throw Error("simulator: env " + std::to_string(envs[k]) + " was never reset");
  }
  const auto t0 = Clock::now();
  for (size_t k = 0; k < envs.size(); ++k)
    if (!envs_[envs[k]]->done) apply_action(*envs_[envs[k]], actions[k]);
  timing_.motion_ms = ms_since(t0);
  observe(envs, env_done ? &env_done : nullptr);
}

void Simulator::observe(std::span<const size_t> envs, const EnvDone* env_done) {
  auto t0 = Clock::now();
  const size_t n = envs.size();
  if (!subset_frames_[n - 1]) {
    subset_frames_[n - 1] = std::make_unique<render::FrameBatch>();
    subset_frames_[n - 1]->resize(n, config_.camera);
  }
  render::FrameBatch& scratch = *subset_frames_[n - 1];
  subset_views_.clear();
  for (size_t i : envs) {
    const EnvState& env = *envs_[i];
    subset_views_.emplace_back(&env.episode.scene->render_scene(), env.T_world_agent, env.episode.scene->floor_z());
  }
  renderer_->render(subset_views_, scratch);
  for (size_t k = 0; k < n; ++k) {
    std::memcpy(frames_.rgb(envs[k]).data(), scratch.rgb(k).data(), scratch.rgb(k).size_bytes());
    std::memcpy(frames_.depth(envs[k]).data(), scratch.depth(k).data(), scratch.depth(k).size_bytes());
  }
  timing_.render_ms = ms_since(t0);
  t0 = Clock::now();
  ground_truth(envs, env_done);
  timing_.ground_truth_ms = ms_since(t0);
}

void Simulator::observe() {
  auto t0 = Clock::now();
  for (size_t k = 0; k < envs_.size(); ++k) {
    const EnvState& env = *envs_[k];
    views_[k] = render::View(&env.episode.scene->render_scene(), env.T_world_agent, env.episode.scene->floor_z());
  }
  renderer_->render(views_, frames_);
  timing_.render_ms = ms_since(t0);
  t0 = Clock::now();
  ground_truth({});
  timing_.ground_truth_ms = ms_since(t0);
}

void Simulator::ground_truth(std::span<const size_t> envs, const EnvDone* env_done) {
  if (!config_.ground_truth) {
    if (env_done != nullptr)
      for (size_t j = 0; j < envs.size(); ++j) (*env_done)(j);
    return;
  }
  const int v = config_.projection.vision_range;
  const size_t vv = static_cast<size_t>(v) * v;
  const size_t n = envs.empty() ? envs_.size() : envs.size();
  pool_->arena.execute([&] {
    tbb::parallel_for(size_t{0}, n, [&](size_t j) {
      const size_t k = envs.empty() ? j : envs[j];
      EnvState& env = *envs_[k];
      projector_->project(frames_.depth(k), env.gt_patch);
      env.last.new_covered_m2 = nav::update_coverage(env.coverage, env.episode.scene->maps(),
                                                     std::span<const float>(env.gt_patch).subspan(vv), v,
                                                     config_.projection.cell_m, env.T_world_agent);
      env.last.covered_m2 = env.coverage.covered_m2();
      env.last.coverage_ratio = env.coverage.covered_fraction();
      if (env_done != nullptr) (*env_done)(j);
    });
  });
}

}  // namespace ans::sim
