#pragma once
// The local policy's imitation target, as the reference's _get_gt_action (Chaplot et al., exploration_env.py): the
// short-term goal comes from the plan on the PREDICTED map at the ESTIMATED pose (the local policy's binned inputs
// are relative to it), the expert action from planning on the GROUND-TRUTH map at the TRUE pose toward that same
// short-term goal. The ground-truth map is accumulated per episode from the supervision's egocentric projections
// (2 x V x V bits) placed at the true pose in the map frame, T_map_true = T_world_map^-1 * T_world_agent, with the
// mapper's placement (nearest sampling, element-wise max); collisions are marked from the true motion.
//
// With AnsConfig::expert_frame = Estimate the caller passes the agent's estimated pose as T_world_agent: the same
// ground truth is then placed and planned in the frame of the local policy's inputs (a deviation, LEARNING.md).
//
// Plain C++ (no LibTorch). Per environment; reset() allocates once per map size, observe() and action() allocate
// nothing. Without supervision there is no ground truth: valid() is false and action() returns -1.
#include <cstdint>
#include <span>
#include <vector>

#include "agent/mapping/mapper.h"
#include "agent/planning/planner.h"
#include "common/geometry.h"
#include "server/motion/action.h"

namespace ans::learned {

class GroundTruthExpert {
 public:
  // map: the stack's mapper config (map size, cell size, and the server's vision range V of the projections).
  GroundTruthExpert(const mapping::MapperConfig& map, const planning::PlannerConfig& planner);

  void reset();  // episode start: empty map, no collisions, no true pose yet
  // An observation with supervision (proj_bits: 2 x V x V bits, LSB first; T_world_agent: the true pose). At
  // step > 0, last_action is the action that led here (collision marking from the true motion). Throws ans::Error
  // (naming env) when proj_bits does not hold 2 x V x V bits.
  void observe(std::size_t env, int step, std::span<const std::uint8_t> proj_bits, const Pose2& T_world_map,
               const Pose2& T_world_agent, motion::Action last_action);
  void invalidate() { valid_ = false; }  // an observation without supervision
  bool valid() const { return valid_; }

  // motion::Action code (0 forward, 1 left, 2 right) toward short_term_goal (map frame) on the ground truth from
  // the true pose; -1 when invalid or the true pose is off the map. Never Stop: at the goal it turns left (the
  // agent looks around until the next short-term goal moves away), as the acting policy does.
  std::int32_t action(const Eigen::Vector2d& short_term_goal);

  const mapping::MapState& map() const { return map_; }
  const Pose2& T_map_true() const { return T_map_true_; }

 private:
  mapping::Mapper mapper_;
  planning::Planner planner_;
  mapping::MapState map_;
  static constexpr int kWindowCells = 128;  // the expert's planning window (6.4 m at 5 cm)
  planning::PlannerState plan_state_;        // full map: the episode's collision cells only
  planning::PlannerState window_;            // the planning window around the true pose
  std::vector<float> window_obstacle_;
  std::vector<float> ego_;  // 2 x V x V unpacked projection
  std::size_t bytes_ = 0;   // expected proj_bits size
  Pose2 T_map_true_;
  bool valid_ = false;
};

}  // namespace ans::learned
