#include "agent/learned/expert.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "common/error.h"
#include "server/service/observation_codec.h"

namespace ans::learned {

namespace {
mapping::MapperConfig ground_truth_mapper(mapping::MapperConfig m) {
  m.bilinear = false;  // binary ground truth: nearest sampling keeps it binary
  return m;
}
}  // namespace

GroundTruthExpert::GroundTruthExpert(const mapping::MapperConfig& map, const planning::PlannerConfig& planner)
    : mapper_(ground_truth_mapper(map)), planner_(planner) {
  bytes_ = (2 * static_cast<std::size_t>(mapper_.config().projection.patch_cells()) + 7) / 8;
  const nav::GridSpec full = mapper_.map_spec();
  nav::GridSpec w = full;
  w.width = w.height = std::min(full.width, kWindowCells);
  planner_.reset(window_, w);  // sized once; action() only moves its origin (its collision grid stays empty)
  window_obstacle_.assign(static_cast<std::size_t>(w.size()), 0.0f);
  reset();
}

void GroundTruthExpert::reset() {
  mapper_.reset(map_);
  planner_.reset(plan_state_, mapper_.map_spec());
  T_map_true_ = Pose2{};
  valid_ = false;
}

void GroundTruthExpert::observe(std::size_t env, int step, std::span<const std::uint8_t> proj_bits,
                                const Pose2& T_world_map, const Pose2& T_world_agent, motion::Action last_action) {
  if (proj_bits.size() != bytes_)
    throw Error("ans: env " + std::to_string(env) + ": supervision has " + std::to_string(proj_bits.size()) +
                " projection bytes, expected " + std::to_string(bytes_) + " (2 x V x V bits, V = " +
                std::to_string(mapper_.config().projection.vision_range) + ")");
  const Pose2 T_map_true = T_world_map.inverse() * T_world_agent;
  // Collision marking from the true motion (the estimate's motion is what the acting planner sees).
  if (step > 0 && valid_)
    planner_.observe_motion(plan_state_, T_map_true_, T_map_true, last_action == motion::Action::Forward);
  T_map_true_ = T_map_true;
  service::codec::unpack_bits(proj_bits, map_.ego);
  mapper_.aggregate(map_, map_.ego, T_map_true_);
  valid_ = true;
}

std::int32_t GroundTruthExpert::action(const Eigen::Vector2d& short_term_goal) {
  if (!valid_) return -1;
  const nav::GridSpec& full = plan_state_.collision.spec;
  const Eigen::Vector2i at = full.cell_of(T_map_true_.x, T_map_true_.y);
  if (!full.contains(at.x(), at.y())) return -1;
  // Plan in a window around the true pose (the short-term goal is within step_m of the estimate, so near unless
  // the estimate drifted; a goal outside is clamped to the window's edge): a full-map FMM per step would cost
  // several times the acting planner's work. The window holds the ground truth and the collision cells.
  nav::GridSpec& g = window_.collision.spec;
  const int x0 = std::clamp(at.x() - g.width / 2, 0, full.width - g.width);
  const int y0 = std::clamp(at.y() - g.height / 2, 0, full.height - g.height);
  g.origin = full.origin + Eigen::Vector2d(x0, y0) * full.cell_m;
  for (int iy = 0; iy < g.height; ++iy)
    for (int ix = 0; ix < g.width; ++ix) {
      const std::int64_t k = full.index(x0 + ix, y0 + iy);
      window_obstacle_[static_cast<std::size_t>(g.index(ix, iy))] =
          plan_state_.collision.data[static_cast<std::size_t>(k)] ? 1.0f : map_.obstacle.data[static_cast<std::size_t>(k)];
    }
  const Eigen::Vector2i a = g.cell_of(T_map_true_.x, T_map_true_.y);
  const planning::PlanResult plan = planner_.plan(window_, window_obstacle_, T_map_true_, short_term_goal);
  // The waypoint: the cell within step_m of the true pose nearest to the goal along the ground-truth FMM field,
  // also when the goal itself is within step_m (plan() then aims straight at it, through a wall if one is between;
  // the FMM field goes around). The agent's own cell when nothing is nearer: the goal is reached.
  const planning::PlannerConfig& c = planner_.config();
  const Eigen::Vector2d agent(T_map_true_.x, T_map_true_.y);
  const nav::FastMarching& f = window_.to_goal;
  const int k = static_cast<int>(std::ceil(c.step_m / g.cell_m)) + 1;
  float best = f.at(a.x(), a.y());
  Eigen::Vector2d waypoint = agent;
  bool moved = false;
  for (int dy = -k; dy <= k; ++dy) {
    for (int dx = -k; dx <= k; ++dx) {
      const float v = f.at(a.x() + dx, a.y() + dy);
      const Eigen::Vector2d p = g.center_of(a.x() + dx, a.y() + dy);
      if (v < best && (p - agent).norm() <= c.step_m) best = v, waypoint = p, moved = true;
    }
  }
  // The goal cell is the FMM source (distance 0): aim at the goal point itself when it is the best cell.
  if (moved && best == 0.0f) waypoint = plan.goal_used;
  const Eigen::Vector2d to = waypoint - agent;
  if (!moved || to.norm() < 0.5 * g.cell_m) return 1;  // at the goal: turn (never a silent Stop)
  const double angle_deg = rad2deg(wrap_angle(std::atan2(to.y(), to.x()) - T_map_true_.theta));
  if (angle_deg > c.turn_threshold_deg) return 1;
  if (angle_deg < -c.turn_threshold_deg) return 2;
  return 0;
}

}  // namespace ans::learned
