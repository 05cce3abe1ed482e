#include "agent/policies/agent_stack.h"

#include <cmath>
#include <limits>
#include <string>

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "common/error.h"
#include "common/log.h"

namespace ans::policies {

namespace {
constexpr std::size_t kIdle = std::numeric_limits<std::size_t>::max();
}

struct AgentStack::Pool {
  explicit Pool(int threads) : arena(threads > 0 ? threads : tbb::task_arena::automatic) {}
  tbb::task_arena arena;
};

void AgentStackConfig::validate() const {
  mapper.validate();
  require(log_every >= 1, "agent stack: log_every must be >= 1");
  require(max_steps >= 1, "agent stack: max_steps must be >= 1");
  require(threads >= 0, "agent stack: threads must be >= 0");
}

void AgentStackConfig::set_camera(int width, int height, double hfov_deg, double height_m) {
  mapper.projection.width = width;
  mapper.projection.height = height;
  mapper.projection.hfov_deg = hfov_deg;
  mapper.projection.camera_height_m = height_m;
}

void DepthPerception::update(std::span<const std::size_t> envs, std::span<const AgentObservation> obs,
                             std::span<Pose2> T_map_agent, std::span<mapping::MapState> maps,
                             const ParallelFor& parallel) {
  parallel(envs.size(), [&](std::size_t k) {
    const std::size_t env = envs[k];
    if (obs[k].step > 0) T_map_agent[env] = T_map_agent[env] * obs[k].odometry;
    const mapping::MapperConfig& mc = mapper_.config();
    if (!mc.scan_match.enabled || obs[k].step == 0) {
      mapper_.update(maps[env], obs[k].depth_m, T_map_agent[env]);
      return;
    }
    mapping::MapState& m = maps[env];
    mapper_.project(m, obs[k].depth_m);
    const int V = mc.projection.vision_range;
    T_map_agent[env] = mapping::match_scan(m.obstacle, m.explored, std::span<const float>(m.ego).first(
                                               static_cast<std::size_t>(V) * V),
                                           V, mc.projection.cell_m, T_map_agent[env], mc.scan_match, m.scan_points)
                           .T_map_agent;
    mapper_.aggregate(m, m.ego, T_map_agent[env]);
  });
}

AgentStack::AgentStack(const AgentStackConfig& config, Policy& policy, Perception* perception)
    : config_(config), policy_(policy), mapper_((config.validate(), config.mapper)) {
  require(policy.size() >= 1, "agent stack: the policy has no environments");
  pool_ = std::make_unique<Pool>(config_.threads);
  parallel_ = [pool = pool_.get()](std::size_t count, const std::function<void(std::size_t)>& body) {
    if (count == 0) return;
    if (count == 1) return body(0);
    pool->arena.execute([&] { tbb::parallel_for(std::size_t{0}, count, [&](std::size_t k) { body(k); }); });
  };
  if (perception == nullptr) own_perception_ = std::make_unique<DepthPerception>(mapper_);
  perception_ = perception ? perception : own_perception_.get();
  const std::size_t n = policy.size();
  round_obs_.reserve(n);
  T_before_.resize(n);
  act_envs_.reserve(n);
  act_in_.reserve(n);
  act_out_.reserve(n);
  maps_.resize(n);
  records_.resize(n);
  actions_.assign(n, motion::Action::TurnLeft);
  T_map_agent_.resize(n);
  goal_map_.resize(n);
}

AgentStack::~AgentStack() = default;

void AgentStack::start(std::size_t env, const EpisodeStart& episode) {
  require(env < size(), "agent stack: env " + std::to_string(env) + " out of range");
  mapper_.reset(maps_[env]);
  policy_.reset(env, mapper_.map_spec(), episode.seed);
  T_map_agent_[env] = Pose2{};
  actions_[env] = motion::Action::TurnLeft;
  goal_map_[env].reset();
  if (episode.goal) {
    const Pose2 g = episode.T_world_map.inverse() * Pose2{episode.goal->x(), episode.goal->y(), 0.0};
    goal_map_[env] = Eigen::Vector2d(g.x, g.y);
  }
  EpisodeRecord& r = records_[env];
  r = EpisodeRecord{};
  r.episode_id = episode.episode_id;
  r.scene_id = episode.scene_id;
  r.explorable_m2 = episode.explorable_m2;
  r.T_world_map = episode.T_world_map;
  r.goal = episode.goal;
  const std::size_t points = static_cast<std::size_t>(config_.max_steps) + 1;
  const std::size_t curve = points / static_cast<std::size_t>(config_.log_every) + 2;
  r.true_trajectory.reserve(points);
  r.estimated_trajectory.reserve(points);
  r.curve_steps.reserve(curve);
  r.curve_m2.reserve(curve);
  r.curve_ratio.reserve(curve);
  r.goals.reserve(256);
  perception_->reset(env, episode);
}

void AgentStack::observe(std::size_t env, const AgentObservation& obs) {
  observe_round(std::span<const std::size_t>(&env, 1), std::span<const AgentObservation>(&obs, 1));
}

void AgentStack::observe_all(std::span<const std::size_t> envs,
                             const std::function<AgentObservation(std::size_t)>& observation) {
  round_obs_.clear();
  for (std::size_t env : envs) round_obs_.push_back(observation(env));
  observe_round(envs, round_obs_);
}

bool AgentStack::at_map_edge(const Pose2& T_map_agent) const {
  // Within a step and a robot radius of the border: the next step could leave the map, whose cells the planner
  // and the mapper index.
  constexpr double kMarginM = 0.5;
  const nav::GridSpec g = mapper_.map_spec();
  const Eigen::Vector2d lo = g.origin.array() + kMarginM;
  const Eigen::Vector2d hi = g.origin + Eigen::Vector2d(g.width, g.height) * g.cell_m - Eigen::Vector2d::Constant(kMarginM);
  return !(T_map_agent.x > lo.x() && T_map_agent.y > lo.y() && T_map_agent.x < hi.x() && T_map_agent.y < hi.y());
}

void AgentStack::observe_round(std::span<const std::size_t> envs, std::span<const AgentObservation> obs) {
  for (std::size_t env : envs)
    if (env >= size()) throw Error("agent stack: env " + std::to_string(env) + " out of range");
  for (std::size_t env : envs) T_before_[env] = T_map_agent_[env];
  perception_->update(envs, obs, T_map_agent_, maps_, parallel_);
  parallel_(envs.size(), [&](std::size_t k) {
    const std::size_t env = envs[k];
    const AgentObservation& o = obs[k];
    EpisodeRecord& r = records_[env];
    if (o.step > 0) policy_.observe(env, T_before_[env], T_map_agent_[env], actions_[env]);
    if (!r.true_trajectory.empty()) {
      const Pose2& p = r.true_trajectory.back();
      r.path_length_m += std::hypot(o.T_world_agent.x - p.x, o.T_world_agent.y - p.y);
    }
    r.true_trajectory.push_back(o.T_world_agent);
    r.estimated_trajectory.push_back(r.T_world_map * T_map_agent_[env]);
    r.steps = o.step;
    r.collisions += o.collided ? 1 : 0;
    if (o.step % config_.log_every == 0 || o.done) {
      if (r.curve_steps.empty() || r.curve_steps.back() != o.step) {
        r.curve_steps.push_back(o.step);
        r.curve_m2.push_back(o.covered_m2);
        r.curve_ratio.push_back(o.coverage_ratio);
      }
    }
    if (o.done) {
      r.stopped = o.step > 0 && actions_[env] == motion::Action::Stop && !r.left_map;
      if (r.goal) r.goal_distance_m = (Eigen::Vector2d(o.T_world_agent.x, o.T_world_agent.y) - *r.goal).norm();
    }
  });
  act_envs_.clear();
  act_in_.clear();
  for (std::size_t k = 0; k < envs.size(); ++k) {
    if (obs[k].done) continue;
    const std::size_t env = envs[k];
    if (at_map_edge(T_map_agent_[env])) {
      // A scene larger than the map around the start (a real building, an MP3D house): the episode ends here
      // instead of the planner failing the whole run; one line says which episode and what map would fit.
      actions_[env] = motion::Action::Stop;
      EpisodeRecord& r = records_[env];
      if (!r.left_map) {
        r.left_map = true;
        const nav::GridSpec g = mapper_.map_spec();
        log::warn("agent", "episode ", r.episode_id, ": the agent reached the edge of its map (", g.width, " cells = ",
                  g.width * g.cell_m, " m across, centred on the start) at step ", obs[k].step,
                  "; the episode ends there. A larger --map-size fits this scene");
      }
      continue;
    }
    PolicyInput in;
    in.map = &maps_[env];
    in.T_map_agent = T_map_agent_[env];
    in.goal = goal_map_[env];
    in.obs = &obs[k];
    act_envs_.push_back(env);
    act_in_.push_back(in);
  }
  act_out_.assign(act_envs_.size(), motion::Action::TurnLeft);
  policy_.act_batch(act_envs_, act_in_, act_out_, parallel_);
  for (std::size_t k = 0; k < act_envs_.size(); ++k) {
    const std::size_t env = act_envs_[k];
    actions_[env] = act_out_[k];
    EpisodeRecord& r = records_[env];
    if (const auto goal = policy_.long_term_goal(env)) {
      const Pose2 w = r.T_world_map * Pose2{goal->x(), goal->y(), 0.0};
      const Eigen::Vector2d gw(w.x, w.y);
      if ((r.goals.empty() || (r.goals.back() - gw).norm() > 1e-9) && r.goals.size() < r.goals.capacity())
        r.goals.push_back(gw);
    }
  }
}

std::vector<EpisodeRecord> run_episodes(AgentStack& stack, EnvBackend& backend, const EpisodeHooks& hooks) {
  const std::size_t n = stack.size();
  const std::size_t total = backend.num_episodes();
  require(backend.size() == n, "episodes: the backend has " + std::to_string(backend.size()) +
                                   " environments for an agent stack of " + std::to_string(n));
  require(total >= n, "explore: " + std::to_string(total) + " episodes for " + std::to_string(n) +
                          " environments (use at most one env per episode)");
  std::vector<EpisodeRecord> out(hooks.keep_records ? total : 0);
  std::vector<std::size_t> episode_of(n, kIdle);
  std::vector<std::size_t> active, started;
  std::vector<motion::Action> actions;
  active.reserve(n);
  started.reserve(n);
  actions.reserve(n);
  auto observation = [&](std::size_t env) { return backend.observation(env); };
  std::size_t next = 0;
  std::vector<std::size_t> retry;  // lost episodes to run again, oldest first
  std::vector<int> attempts(hooks.keep_records ? total : 0, 0);
  auto has_next = [&] { return !retry.empty() || next < total; };
  auto start = [&](std::size_t env) {
    std::size_t index;
    if (!retry.empty()) {
      index = retry.front();
      retry.erase(retry.begin());
    } else {
      index = next++;
    }
    if (!attempts.empty()) ++attempts[index];
    episode_of[env] = index;
    stack.start(env, backend.start(env, index));
  };
  for (std::size_t env = 0; env < n && has_next(); ++env) {
    start(env);
    active.push_back(env);
  }
  stack.observe_all(active, observation);
  while (true) {
    // Finished episodes hand their env to the next one (a reset renders one view); the new episodes' first
    // observations are one round.
    active.clear();
    started.clear();
    for (std::size_t env = 0; env < n; ++env) {
      if (episode_of[env] == kIdle) continue;
      const AgentObservation o = backend.observation(env);
      if (o.done) {
        if (o.lost) {
          if (hooks.on_episode_lost) hooks.on_episode_lost(env, stack.record(env));
          if (hooks.retry_lost) retry.push_back(episode_of[env]);
        } else {
          if (hooks.on_episode_end) hooks.on_episode_end(env, stack.record(env));
          if (hooks.keep_records) {
            out[episode_of[env]] = stack.take_record(env);
            out[episode_of[env]].attempts = attempts[episode_of[env]];
          }
        }
        episode_of[env] = kIdle;
        if (has_next()) {
          start(env);
          started.push_back(env);
        }
      }
      if (episode_of[env] != kIdle) active.push_back(env);
    }
    if (!started.empty()) stack.observe_all(started, observation);
    if (active.empty() || (hooks.stop && hooks.stop())) break;
    actions.clear();
    for (std::size_t env : active) actions.push_back(stack.action(env));
    backend.step(active, actions);
    stack.observe_all(active, observation);
    if (hooks.on_step)
      for (std::size_t env : active) hooks.on_step(env);
  }
  return out;
}

}  // namespace ans::policies
