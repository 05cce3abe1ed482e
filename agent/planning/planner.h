#pragma once
// The planner of Active Neural SLAM: Fast Marching distance from the long-term goal on the predicted obstacle map
// (unexplored counts as free, obstacles dilated, collision cells added), and the short-term goal = the cell with the
// smallest distance within step_m of the agent (the farthest point along the path within 0.25 m). Goal unreachable
// -> the reachable cell nearest to it. Collision marking as the reference: when a forward step moved less than
// collision_threshold_m, a length x width block of cells ahead (starting buffer cells ahead) becomes an obstacle for
// the episode; the width grows by 2 (up to collision_width_max) while the agent stays within 5 cm. Traversable =
// not within dilation_radius_m of a map obstacle, or within agent_clearance_m of the agent, or on the agent's
// path so far; then not within dilation_radius_m of a collision cell; the agent's own 3 x 3 cells always. A goal
// unreachable so is planned again with the map's obstacles dilated by half (a gap the dilation closed, or an
// obstacle edge smeared by pose error; half still closes one-cell holes in a thin mapped wall) before the nearest
// reachable cell stands in for it.
//
// The march from the goal is guided toward the agent (PlannerConfig::guide_weight): it fixes a band around the path
// and the window the short-term goal is read in, not the disk of the agent's distance; a goal cut off from the agent
// is found by a flood fill after a budget of marched cells, not by marching the goal's whole side of the map; and
// between plans to the same goal the field is repaired above the lowest distance the map's changes touched
// (PlannerConfig::repair_field) instead of marched anew (tests/agent/planning/guided_plan_test.cpp compares the plans
// with the plain march's on recorded FBE maps).
//
// All positions are in the map frame of the grid (mapping/mapper.h); angles counter-clockwise, positive = left.
#include <cstdint>
#include <span>
#include <vector>

#include "common/geometry.h"
#include "server/nav/fast_marching.h"
#include "server/nav/grid.h"

namespace ans::planning {

struct PlannerConfig {
  float obstacle_threshold = 0.5f;   // map value above which a cell is an obstacle
  double dilation_radius_m = 0.1;    // obstacles grown by this (the robot radius)
  double step_m = 0.25;              // short-term goal horizon
  double goal_radius_m = 0.25;       // the long-term goal counts as reached within this
  double agent_clearance_m = 0.1;    // cells this close to the agent are always free (mapping noise under it)
  double collision_threshold_m = 0.2;
  int collision_length_cells = 2, collision_buffer_cells = 3, collision_width_max = 9;
  int stuck_steps = 8;               // consecutive collisions after which the result says stuck
  double turn_threshold_deg = 15.0;  // deterministic local policy
  // The march from the goal is guided toward the agent (nav::FastMarching::run_toward, A*-ordered with this weight
  // on the straight distance to the agent): it visits a band around the path instead of a disk of the goal's
  // distance (~1/3 of the cells on FBE maps). 0 = the plain march (every cell below the agent's distance). 0.7: the
  // same deterministic action as the plain march on 99% of FBE steps, distances within ~3%; at 1 the first-order
  // values it corrects cost more cells than it saves (tests/agent/planning/guided_plan_test.cpp, docs/BENCHMARKS.md).
  float guide_weight = 0.7f;
  // The goal's distance field is repaired between plans to the same goal instead of marched anew: the cells below
  // the lowest distance a changed cell touched are kept (nav::FastMarching::restart_above), the rest re-marched.
  bool repair_field = true;
  void validate() const;
};

// Per-environment state: collision cells and the planning workspaces. No allocation per step after reset().
struct PlannerState {
  nav::Grid<uint8_t> collision;   // episode-long collision obstacles
  nav::Grid<uint8_t> visited;     // cells the agent's estimated path crossed: known free (as the reference)
  // The cell indices set in collision / visited, so planning visits them without scanning the grid.
  std::vector<int64_t> collision_cells, visited_cells;
  std::vector<uint8_t> traversable;
  nav::FastMarching to_goal;
  // The field in to_goal (for repair_field): marched from field_goal (-1: none) on field_mask.
  std::vector<uint8_t> field_mask;
  int64_t field_goal = -1;
  std::uint64_t fields_repaired = 0, fields_marched = 0;  // this episode's plans
  std::vector<uint8_t> flooded;        // the cells reachable from the agent (when the goal is not)
  std::vector<int32_t> flood_queue;    // ... in the order the flood fill found them
  bool flood_current = false;          // flooded is of the traversable grid as it is now
  int collision_width = 1;
  int consecutive_collisions = 0;
  std::vector<Eigen::Vector2i> dilation, clearance;  // disk offsets in cells, for the map's cell size
  std::vector<Eigen::Vector2i> half_dilation;        // the replan's, half the radius
};

struct PlanResult {
  Eigen::Vector2d short_term_goal{0, 0};  // map frame, metres
  double distance_m = 0.0;                // from the agent to the short-term goal
  double angle_deg = 0.0;                 // relative to the agent heading, positive = to the left
  double goal_distance_m = 0.0;           // geodesic distance from the agent to the goal used (inf = none)
  Eigen::Vector2d goal_used{0, 0};        // the long-term goal, or the nearest reachable cell to it
  bool goal_reachable = true;             // false: goal_used was substituted
  bool goal_reached = false;              // within goal_radius_m of goal_used
  bool stuck = false;                     // stuck_steps consecutive collisions
};

enum class LocalAction { Stop, Forward, TurnLeft, TurnRight };

class Planner {
 public:
  explicit Planner(const PlannerConfig& config = {});
  const PlannerConfig& config() const { return config_; }

  void reset(PlannerState& state, const nav::GridSpec& map) const;
  // After every action: marks the path as visited, and collision cells when a forward step moved less than
  // collision_threshold_m.
  // Returns whether it counted as a collision.
  bool observe_motion(PlannerState& state, const Pose2& T_map_before, const Pose2& T_map_after, bool forward) const;
  // obstacle: the predicted obstacle map over the reset() grid.
  PlanResult plan(PlannerState& state, std::span<const float> obstacle, const Pose2& T_map_agent,
                  const Eigen::Vector2d& goal) const;

 private:
  // When state.to_goal holds a field from goal_cell: restarts it above the lowest distance a cell whose
  // traversability changed since touched, and marches on to the agent; false when there is nothing to repair.
  bool repair_field(PlannerState& state, int64_t goal_cell, int64_t agent_index) const;
  // The end of march_to_agent() and repair_field(): run_toward with the window's margin, a flood fill past a budget.
  void finish_march(PlannerState& state, int64_t goal_cell, int64_t agent_index) const;
  // state.flooded / flood_queue := the traversable cells 4-connected to `start` (always the agent's cell; done once
  // per traversable grid).
  void flood_from(PlannerState& state, int64_t start) const;
  // The half-size of the window around the agent the short-term goal is chosen in, in cells.
  int window_cells(double cell_m) const;
  // state.to_goal := the distance from goal cell (gx, gy), marched until the agent's cell and its window are fixed.
  void march_to_agent(PlannerState& state, int gx, int gy, int64_t agent_index) const;
  // full: grow the map's obstacles by dilation_radius_m, else by half of it (collision cells fully either way).
  void build_traversable(PlannerState& state, std::span<const float> obstacle, const Pose2& T_map_agent,
                         bool full) const;

  PlannerConfig config_;
};

// The deterministic local policy: stop at the goal, turn toward the short-term goal when |angle| > threshold,
// else forward.
LocalAction deterministic_action(const PlanResult& plan, const PlannerConfig& config);

}  // namespace ans::planning
