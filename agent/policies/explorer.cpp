#include "agent/policies/explorer.h"

#include <limits>
#include <string>

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "common/error.h"

namespace ans::policies {

namespace {
constexpr size_t kIdle = std::numeric_limits<size_t>::max();
}

struct Explorer::Pool {
  explicit Pool(int threads) : arena(threads > 0 ? threads : tbb::task_arena::automatic) {}
  tbb::task_arena arena;
};

void ExploreConfig::validate() const {
  sim.validate();
  mapper.validate();
  require(log_every >= 1, "explore: log_every must be >= 1");
  require(threads >= 0, "explore: threads must be >= 0");
}

Explorer::Explorer(const ExploreConfig& config, const motion::MotionModel& model, Policy& policy)
    : config_(config), policy_(policy), mapper_([&] {
        // The mapper sees the simulator's camera.
        mapping::MapperConfig m = config.mapper;
        m.projection.width = config.sim.camera.width;
        m.projection.height = config.sim.camera.height;
        m.projection.hfov_deg = config.sim.camera.hfov_deg;
        m.projection.camera_height_m = config.sim.camera.height_m;
        return m;
      }()) {
  config_.validate();
  require(policy.size() >= 1, "explore: the policy has no environments");
  pool_ = std::make_unique<Pool>(config_.threads);
  sim_ = std::make_unique<sim::Simulator>(config_.sim, model, policy.size());
  const size_t n = policy.size();
  maps_.resize(n);
  live_.resize(n);
  episode_index_.assign(n, kIdle);
  actions_.assign(n, motion::Action::TurnLeft);
  T_map_before_.resize(n);
}

Explorer::~Explorer() = default;

Pose2 Explorer::T_map_agent(size_t env) const {
  const sim::EnvState& s = sim_->state(env);
  return s.episode.T_world_start.between(s.T_world_odom);
}

void Explorer::start(size_t env, const sim::EpisodeSpec& episode, size_t index) {
  sim_->reset(env, episode);
  const sim::EnvState& s = sim_->state(env);
  mapper_.reset(maps_[env]);
  policy_.reset(env, mapper_.map_spec(), episode.seed);
  EpisodeRecord& r = live_[env];
  r = EpisodeRecord{};
  r.episode_id = episode.id;
  r.scene_id = episode.scene->id();
  r.explorable_m2 = s.region.area_m2;
  r.T_world_map = s.episode.T_world_start;
  const size_t points = static_cast<size_t>(config_.sim.max_steps) + 1;
  r.true_trajectory.reserve(points);
  r.estimated_trajectory.reserve(points);
  r.curve_steps.reserve(points / config_.log_every + 2);
  r.curve_m2.reserve(points / config_.log_every + 2);
  r.curve_ratio.reserve(points / config_.log_every + 2);
  r.goals.reserve(256);
  episode_index_[env] = index;
  T_map_before_[env] = T_map_agent(env);
}

void Explorer::after_observation(size_t env) {
  const sim::EnvState& s = sim_->state(env);
  const sim::StepResult& res = s.last;
  EpisodeRecord& r = live_[env];
  const Pose2 T_map = T_map_agent(env);
  if (s.step > 0) policy_.observe(env, T_map_before_[env], T_map, actions_[env]);
  T_map_before_[env] = T_map;
  mapper_.update(maps_[env], sim_->frames().depth(env), T_map);
  r.true_trajectory.push_back(s.T_world_agent);
  r.estimated_trajectory.push_back(s.T_world_odom);
  r.steps = s.step;
  r.collisions += res.collided ? 1 : 0;
  if (s.step % config_.log_every == 0 || res.done) {
    if (r.curve_steps.empty() || r.curve_steps.back() != s.step) {
      r.curve_steps.push_back(s.step);
      r.curve_m2.push_back(res.covered_m2);
      r.curve_ratio.push_back(res.coverage_ratio);
    }
  }
  if (res.done) {
    r.stopped = s.step < config_.sim.max_steps;
    if (s.episode.goal) r.goal_distance_m = (Eigen::Vector2d(s.T_world_agent.x, s.T_world_agent.y) - *s.episode.goal).norm();
    return;
  }
  PolicyInput in;
  in.map = &maps_[env];
  in.T_map_agent = T_map;
  if (s.episode.goal) {
    const Pose2 g = s.episode.T_world_start.inverse() * Pose2{s.episode.goal->x(), s.episode.goal->y(), 0.0};
    in.goal = Eigen::Vector2d(g.x, g.y);
  }
  actions_[env] = policy_.act(env, in);
  if (const auto goal = policy_.long_term_goal(env)) {
    const Pose2 w = s.episode.T_world_start * Pose2{goal->x(), goal->y(), 0.0};
    const Eigen::Vector2d gw(w.x, w.y);
    if ((r.goals.empty() || (r.goals.back() - gw).norm() > 1e-9) && r.goals.size() < r.goals.capacity())
      r.goals.push_back(gw);
  }
}

std::vector<EpisodeRecord> Explorer::run(std::span<const sim::EpisodeSpec> episodes) {
  std::vector<EpisodeRecord> out(episodes.size());
  const size_t n = policy_.size();
  require(episodes.size() >= n, "explore: " + std::to_string(episodes.size()) + " episodes for " +
                                    std::to_string(n) + " environments (use at most one env per episode)");
  size_t next = 0;
  auto for_active = [&](auto&& f) {
    pool_->arena.execute([&] {
      tbb::parallel_for(size_t{0}, n, [&](size_t env) {
        if (episode_index_[env] != kIdle) f(env);
      });
    });
  };
  for (size_t env = 0; env < n && next < episodes.size(); ++env) start(env, episodes[next], next), ++next;
  for_active([&](size_t env) { after_observation(env); });
  while (true) {
    // Finished episodes hand their env to the next one (resets render one view each).
    bool any_active = false;
    for (size_t env = 0; env < n; ++env) {
      if (episode_index_[env] == kIdle) continue;
      if (sim_->state(env).done) {
        if (end_hook_) end_hook_(*this, env, live_[env]);
        out[episode_index_[env]] = std::move(live_[env]);
        episode_index_[env] = kIdle;
        if (next < episodes.size()) {
          start(env, episodes[next], next);
          ++next;
          after_observation(env);
        }
      }
      any_active = any_active || episode_index_[env] != kIdle;
    }
    if (!any_active) break;
    sim_->step(actions_);
    for_active([&](size_t env) { after_observation(env); });
    if (step_hook_)
      for (size_t env = 0; env < n; ++env)
        if (episode_index_[env] != kIdle) step_hook_(*this, env);
  }
  return out;
}

}  // namespace ans::policies
