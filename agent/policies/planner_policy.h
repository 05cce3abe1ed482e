#pragma once
// Policies that follow the Fast Marching planner with the deterministic local policy (turn toward the short-term
// goal when |angle| > 15 deg, else forward):
// - FbePolicy: frontier-based exploration, the paper's FBE ablation. The long-term goal is the closest frontier by
//   geodesic distance on the planner's traversable grid, re-chosen every goal_interval_steps (25) or when it is
//   reached or unreachable. It never stops: with no frontier left it turns in place and looks again later.
// - PointGoalPolicy: plans to the given goal and stops within stop_radius_m (0.2 m) of it (by the pose estimate).
#include <vector>

#include "agent/planning/planner.h"
#include "agent/policies/frontier.h"
#include "agent/policies/policy.h"
#include "server/nav/fast_marching.h"

namespace ans::policies {

struct FbeConfig {
  int goal_interval_steps = 25;
  // The camera (1.25 m up, 90 deg FOV) cannot see the floor within ~1.25 m, so the unseen hole under the robot
  // would always be the closest "frontier" and the robot would chase it forever. Cells within this radius of
  // places the robot has been count as known for the frontier search (the map itself is unchanged). When no such
  // frontier is left, the search falls back to the plain explored map, so those blind spots are visited last.
  double visited_radius_m = 1.0;
  // A frontier that was reached (or proved unreachable) and is still a frontier cannot be seen from where the robot
  // can go (under furniture, behind a gap the robot does not fit through): frontier cells within this radius of
  // such a goal are excluded for the rest of the episode. Also applied after max_goal_tries re-choices of the
  // same goal (the robot keeps failing to get there).
  double exclusion_radius_m = 0.5;
  int max_goal_tries = 3;
  // No frontier left: turn in place and search again after this many steps (1 = every step).
  int no_frontier_retry_steps = 4;
  FrontierConfig frontier;
  planning::PlannerConfig planner;
  void validate() const;
};

class FbePolicy final : public Policy {
 public:
  FbePolicy(size_t num_envs, const FbeConfig& config = {});
  std::string_view name() const override { return "fbe"; }
  void reset(size_t env, const nav::GridSpec& map, uint64_t seed) override;
  void observe(size_t env, const Pose2& T_map_before, const Pose2& T_map_after, motion::Action action) override;
  motion::Action act(size_t env, const PolicyInput& in) override;
  std::optional<Eigen::Vector2d> long_term_goal(size_t env) const override;
  // Goals chosen so far in this episode (map frame), for pictures. Capacity reserved at reset.
  const std::vector<Eigen::Vector2d>& goal_history(size_t env) const { return envs_.at(env).history; }
  // The planner's state of env (its field reuse counts, for tests and benchmarks).
  const planning::PlannerState& planner_state(size_t env) const { return envs_.at(env).planner; }

 private:
  struct Env {
    planning::PlannerState planner;
    nav::FastMarching from_agent;
    FrontierFinder finder;
    nav::Grid<uint8_t> visited;  // within visited_radius_m of a past pose estimate
    nav::Grid<float> known;      // max(explored, visited), rebuilt at each goal choice
    nav::Grid<uint8_t> excluded; // frontier cells ruled out (see exclusion_radius_m)
    int goal_tries = 0;          // consecutive choices of (nearly) the same goal
    Eigen::Vector2d goal{0, 0};
    bool has_goal = false;
    int steps_since_goal = 0;
    int retry_at = 0;            // no goal: the steps_since_goal at which to search again
    std::vector<Eigen::Vector2d> history;
    explicit Env(const FrontierConfig& c) : finder(c) {}
  };
  bool choose_goal(Env& e, const PolicyInput& in) const;
  void mark_visited(Env& e, const Pose2& T_map_agent) const;
  void exclude_around(Env& e, const Eigen::Vector2d& goal) const;

  FbeConfig config_;
  planning::Planner planner_;
  std::vector<Env> envs_;
  std::vector<Eigen::Vector2i> visited_disk_;  // cell offsets within visited_radius_m
  double visited_cell_m_ = 0.0;
};

struct PointGoalConfig {
  double stop_radius_m = 0.2;
  planning::PlannerConfig planner;
  void validate() const;
};

class PointGoalPolicy final : public Policy {
 public:
  PointGoalPolicy(size_t num_envs, const PointGoalConfig& config = {});
  std::string_view name() const override { return "pointgoal"; }
  void reset(size_t env, const nav::GridSpec& map, uint64_t seed) override;
  void observe(size_t env, const Pose2& T_map_before, const Pose2& T_map_after, motion::Action action) override;
  // Requires in.goal; Stop once the pose estimate is within stop_radius_m of it.
  motion::Action act(size_t env, const PolicyInput& in) override;
  std::optional<Eigen::Vector2d> long_term_goal(size_t env) const override { return goals_.at(env); }

 private:
  PointGoalConfig config_;
  planning::Planner planner_;
  std::vector<planning::PlannerState> states_;
  std::vector<std::optional<Eigen::Vector2d>> goals_;
};

// "fbe" | "random" | "pointgoal" (with `pointgoal` as its config); throws ans::Error naming the policy otherwise.
std::unique_ptr<Policy> make_policy(std::string_view name, size_t num_envs, const PointGoalConfig& pointgoal = {});

}  // namespace ans::policies
