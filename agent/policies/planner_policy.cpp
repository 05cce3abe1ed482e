#include "agent/policies/planner_policy.h"

#include <cmath>
#include <string>

#include "agent/policies/random_policy.h"
#include "common/error.h"

namespace ans::policies {

namespace {

// The first bound of the march from the agent at a goal choice (doubled until the closest frontier is inside it).
constexpr float kFirstFrontierBoundM = 4.0f;

motion::Action to_action(planning::LocalAction a) {
  switch (a) {
    case planning::LocalAction::Forward: return motion::Action::Forward;
    case planning::LocalAction::TurnLeft: return motion::Action::TurnLeft;
    case planning::LocalAction::TurnRight: return motion::Action::TurnRight;
    case planning::LocalAction::Stop: break;
  }
  return motion::Action::Stop;
}

std::span<const float> cells(const nav::Grid<float>& g) { return g.data; }

}  // namespace

void FbeConfig::validate() const {
  require(goal_interval_steps >= 1, "fbe: goal_interval_steps must be >= 1");
  require(visited_radius_m >= 0.0, "fbe: visited_radius_m must be >= 0");
  require(exclusion_radius_m >= 0.0, "fbe: exclusion_radius_m must be >= 0");
  require(max_goal_tries >= 1, "fbe: max_goal_tries must be >= 1");
  require(no_frontier_retry_steps >= 1, "fbe: no_frontier_retry_steps must be >= 1");
  frontier.validate();
  planner.validate();
}

FbePolicy::FbePolicy(size_t num_envs, const FbeConfig& config)
    : Policy(num_envs), config_(config), planner_(config.planner) {
  config_.validate();
  envs_.reserve(num_envs);
  for (size_t i = 0; i < num_envs; ++i) envs_.emplace_back(config_.frontier);
}

void FbePolicy::reset(size_t env, const nav::GridSpec& map, uint64_t) {
  Env& e = envs_.at(env);
  planner_.reset(e.planner, map);
  for (auto* g : {&e.visited, &e.excluded}) {
    if (g->data.size() != static_cast<size_t>(map.size())) *g = nav::Grid<uint8_t>(map, 0);
    g->spec = map;
    std::fill(g->data.begin(), g->data.end(), uint8_t{0});
  }
  if (e.known.data.size() != static_cast<size_t>(map.size())) e.known = nav::Grid<float>(map, 0.0f);
  e.known.spec = map;
  if (visited_disk_.empty() || visited_cell_m_ != map.cell_m) {
    // Shared by all envs; every env of one policy uses the same map spec, so this runs once.
    visited_disk_.clear();
    const int k = static_cast<int>(std::floor(config_.visited_radius_m / map.cell_m));
    for (int dy = -k; dy <= k; ++dy)
      for (int dx = -k; dx <= k; ++dx)
        if (std::hypot(dx, dy) * map.cell_m <= config_.visited_radius_m) visited_disk_.emplace_back(dx, dy);
    visited_cell_m_ = map.cell_m;
  }
  e.has_goal = false;
  e.steps_since_goal = 0;
  e.retry_at = 0;
  e.goal_tries = 0;
  e.history.clear();
  e.history.reserve(256);  // a goal every 25 steps of a 1000-step episode is 40; re-choices add some
}

void FbePolicy::observe(size_t env, const Pose2& before, const Pose2& after, motion::Action action) {
  planner_.observe_motion(envs_.at(env).planner, before, after, action == motion::Action::Forward);
}

void FbePolicy::mark_visited(Env& e, const Pose2& T_map_agent) const {
  const nav::GridSpec& g = e.visited.spec;
  const Eigen::Vector2i a = g.cell_of(T_map_agent.x, T_map_agent.y);
  for (const Eigen::Vector2i& d : visited_disk_) {
    const int x = a.x() + d.x(), y = a.y() + d.y();
    if (g.contains(x, y)) e.visited.at(x, y) = 1;
  }
}

void FbePolicy::exclude_around(Env& e, const Eigen::Vector2d& goal) const {
  const nav::GridSpec& g = e.excluded.spec;
  const Eigen::Vector2i c = g.cell_of(goal.x(), goal.y());
  const int k = static_cast<int>(std::ceil(config_.exclusion_radius_m / g.cell_m));
  for (int dy = -k; dy <= k; ++dy)
    for (int dx = -k; dx <= k; ++dx)
      if (g.contains(c.x() + dx, c.y() + dy) && std::hypot(dx, dy) * g.cell_m <= config_.exclusion_radius_m)
        e.excluded.at(c.x() + dx, c.y() + dy) = 1;
}

bool FbePolicy::choose_goal(Env& e, const PolicyInput& in) const {
  const mapping::MapState& map = *in.map;
  const Eigen::Vector2d agent(in.T_map_agent.x, in.T_map_agent.y);
  // Planning to the agent's own position builds the planner's traversable grid at this pose (obstacles dilated,
  // collision cells, clearance under the agent) at almost no cost; distances from the agent use that same grid.
  planner_.plan(e.planner, cells(map.obstacle), in.T_map_agent, agent);
  e.from_agent.start(map.obstacle.spec, e.planner.traversable);
  e.from_agent.add_source_point(agent);
  for (size_t k = 0; k < e.known.data.size(); ++k)
    e.known.data[k] = e.visited.data[k] ? 1.0f : map.explored.data[k];
  Eigen::Vector2i cell;
  float distance_m = 0.0f;
  e.steps_since_goal = 0;
  // The nearest frontier is usually a few metres away: march the distances from the agent only as far as needed,
  // doubling the bound until the closest frontier lies inside it by a margin (a frontier cell beyond the bound
  // has no distance yet and counts as reached through a marched cell within reach_cells of it, as a blocked one
  // does; the full march gives it its own, larger distance instead).
  const float margin = static_cast<float>((config_.frontier.reach_cells + 2) * map.obstacle.spec.cell_m);
  bool found = false;
  e.finder.label(map.obstacle, e.known, e.excluded.data);
  for (float bound = kFirstFrontierBoundM;; bound *= 2.0f) {
    e.from_agent.run_until(bound);
    const bool all = e.from_agent.done();
    e.finder.measure(e.from_agent.distances());
    found = e.finder.closest(cell, distance_m);
    // A frontier nearer than min_goal_distance_m is taken only when no farther one exists at all.
    const bool far_enough = distance_m >= static_cast<float>(config_.frontier.min_goal_distance_m);
    if (all || (found && far_enough && distance_m + margin < bound)) break;
  }
  if (!found) {
    // Only the blind spots along the way are left: go and look at them (approaching one reveals it).
    e.finder.find(map.obstacle, map.explored, e.from_agent.distances(), e.excluded.data);
    found = e.finder.closest(cell, distance_m);
  }
  if (!found) {
    e.has_goal = false;
    e.retry_at = config_.no_frontier_retry_steps;  // steps_since_goal is 0 now
    return false;
  }
  const Eigen::Vector2d goal = map.obstacle.spec.center_of(cell.x(), cell.y());
  // The same goal again (the robot has not got there in goal_interval_steps): give up on it after a few tries.
  e.goal_tries = e.has_goal && (goal - e.goal).norm() <= config_.exclusion_radius_m ? e.goal_tries + 1 : 1;
  e.goal = goal;
  e.has_goal = true;
  if (e.goal_tries > config_.max_goal_tries) {
    exclude_around(e, goal);
    e.goal_tries = 0;
    e.has_goal = false;
    e.retry_at = 0;  // another goal at the next step
    return false;
  }
  if (e.history.size() < e.history.capacity()) e.history.push_back(e.goal);
  return true;
}

motion::Action FbePolicy::act(size_t env, const PolicyInput& in) {
  if (in.map == nullptr) throw Error("fbe: no map");
  Env& e = envs_.at(env);
  const std::span<const float> obstacle = cells(in.map->obstacle);
  mark_visited(e, in.T_map_agent);
  planning::PlanResult plan;
  // With no frontier found, look again only every no_frontier_retry_steps (turning meanwhile): the search is the
  // costliest part of a step, and a turn in place reveals little in one step.
  if (!e.has_goal && e.steps_since_goal < e.retry_at) {
    ++e.steps_since_goal;
    return motion::Action::TurnLeft;
  }
  bool need_goal = !e.has_goal || e.steps_since_goal >= config_.goal_interval_steps;
  if (!need_goal) {
    plan = planner_.plan(e.planner, obstacle, in.T_map_agent, e.goal);
    need_goal = plan.goal_reached || !plan.goal_reachable || plan.stuck;
    // Reached, unreachable or stuck: if it is still a frontier next time, it cannot be observed from here.
    if (need_goal) exclude_around(e, e.goal);
  }
  if (need_goal) {
    if (!choose_goal(e, in)) {
      ++e.steps_since_goal;
      return motion::Action::TurnLeft;  // nothing left to explore that we know of: keep looking
    }
    plan = planner_.plan(e.planner, obstacle, in.T_map_agent, e.goal);
  }
  ++e.steps_since_goal;
  const motion::Action a = to_action(planning::deterministic_action(plan, config_.planner));
  // Exploration never ends the episode: a goal reached right away means look around instead.
  return a == motion::Action::Stop ? motion::Action::TurnLeft : a;
}

std::optional<Eigen::Vector2d> FbePolicy::long_term_goal(size_t env) const {
  const Env& e = envs_.at(env);
  return e.has_goal ? std::optional<Eigen::Vector2d>(e.goal) : std::nullopt;
}

void PointGoalConfig::validate() const {
  require(stop_radius_m > 0.0, "pointgoal: stop_radius_m must be > 0");
  planner.validate();
}

PointGoalPolicy::PointGoalPolicy(size_t num_envs, const PointGoalConfig& config)
    : Policy(num_envs), config_(config), planner_([&] {
        planning::PlannerConfig p = config.planner;
        p.goal_radius_m = config.stop_radius_m;  // the planner's "reached" is the success radius
        return p;
      }()),
      states_(num_envs), goals_(num_envs) {
  config_.validate();
}

void PointGoalPolicy::reset(size_t env, const nav::GridSpec& map, uint64_t) {
  planner_.reset(states_.at(env), map);
  goals_.at(env).reset();
}

void PointGoalPolicy::observe(size_t env, const Pose2& before, const Pose2& after, motion::Action action) {
  planner_.observe_motion(states_.at(env), before, after, action == motion::Action::Forward);
}

motion::Action PointGoalPolicy::act(size_t env, const PolicyInput& in) {
  if (in.map == nullptr) throw Error("pointgoal: no map");
  if (!in.goal) throw Error("pointgoal: env " + std::to_string(env) + " has no goal");
  goals_.at(env) = in.goal;
  const planning::PlanResult plan = planner_.plan(states_.at(env), cells(in.map->obstacle), in.T_map_agent, *in.goal);
  return to_action(planning::deterministic_action(plan, planner_.config()));
}

std::unique_ptr<Policy> make_policy(std::string_view name, size_t num_envs, const PointGoalConfig& pointgoal) {
  if (name == "fbe") return std::make_unique<FbePolicy>(num_envs);
  if (name == "random") return std::make_unique<RandomPolicy>(num_envs);
  if (name == "pointgoal") return std::make_unique<PointGoalPolicy>(num_envs, pointgoal);
  throw Error("policy '" + std::string(name) + "' is not one of fbe, random, pointgoal");
}

}  // namespace ans::policies
