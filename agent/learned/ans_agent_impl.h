// Private to the ans_agent*.cpp files (it includes LibTorch): AnsAgent's state, shared by the SLAM half
// (ans_agent_perceive.cpp), the policy half (ans_agent_act.cpp) and the public API (ans_agent.cpp).
#pragma once

#include "agent/learned/ans_agent.h"

#include <ATen/Parallel.h>
#include <torch/torch.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <mutex>
#include <nlohmann/json.hpp>
#include <random>

#include "agent/learned/expert.h"
#include "agent/learned/inputs.h"
#include "agent/learned/weights_slot.h"
#include "agent/networks/binning.h"
#include "agent/networks/modules.h"
#include "agent/networks/spatial.h"
#include "agent/policies/planner_policy.h"
#include "common/error.h"
#include "common/files.h"
#include "common/log.h"
#include "common/rng.h"

namespace ans::learned {

namespace detail {
using Clock = std::chrono::steady_clock;
inline double ms_since(Clock::time_point t) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t).count();
}

inline std::int32_t to_code(planning::LocalAction a) {
  switch (a) {
    case planning::LocalAction::Forward: return 0;
    case planning::LocalAction::TurnLeft: return 1;
    case planning::LocalAction::TurnRight: return 2;
    case planning::LocalAction::Stop: break;
  }
  return 1;  // exploration never stops: a reached goal means look around until the next decision
}

inline torch::Tensor index_tensor(const std::vector<std::int64_t>& v, const torch::Device& d) {
  return torch::from_blob(const_cast<std::int64_t*>(v.data()), {static_cast<std::int64_t>(v.size())}, torch::kInt64)
      .to(d);
}
}  // namespace detail

using detail::Clock;

struct AnsAgent::Impl {
  struct Env {
    planning::PlannerState planner;
    nav::Grid<std::uint8_t> visited;
    Rng rng;
    std::uint64_t episode = 0;
    Pose2 T_world_map, T_map_odom;
    Eigen::Vector2d goal{0, 0};
    Eigen::Vector2i corner{0, 0};
    bool has_goal = false;
    int steps_since_goal = 0, decision = 0, step = 0;
    GlobalSample pending;  // the current decision, completed at the next one or the episode's end
    bool has_pending = false;
    double covered_at_decision = 0.0;
    bool finished = false;
    EpisodeSummary summary;
    double net_ms = 0.0, step_ms = 0.0;
    Clock::time_point last_round;
    bool timed = false;
    motion::Action last_action = motion::Action::TurnLeft;  // the action that led to the next observation
    std::unique_ptr<GroundTruthExpert> expert;  // made at the env's first supervised observation, then reused
    double expert_ms = 0.0;                     // this round's ground-truth map + expert planning
  };

  AnsConfig config;
  networks::Arch arch;
  torch::Device device;
  mapping::Mapper aggregator;
  planning::Planner planner;
  GlobalInputSpec gspec;
  std::size_t n;
  int S, V, G, H;
  Weights weights;
  AnsTiming timing;

  torch::Tensor ego_prev, hidden;  // [n, 2, V, V], [n, H] on the device, per env
  torch::Tensor rgb_u8, global_u8;  // CPU staging, round order: [n, S, S, 3], [n, 8, G, G]
  torch::Tensor frames;            // this round's [k, 3, S, S] on the device
  std::vector<float> preds;        // n x 2 x V x V, per env
  std::vector<int> round_row;      // env -> row of this round (-1: not observed)
  std::size_t round_k = 0;
  double round_net_ms = 0.0;
  Clock::time_point round_start;
  std::vector<Env> envs;
  std::uint64_t next_episode = 0;

  SampleSink* sink = nullptr;
  std::vector<StepSample> steps_out;  // round order
  std::vector<GlobalSample> globals_out;
  std::size_t globals_count = 0;
  // Scratch, reserved for n.
  std::vector<std::int64_t> idx_a, idx_b, idx_c;
  std::vector<float> odo, bins_f, correction;
  std::vector<std::int64_t> bins, orient;
  std::vector<std::size_t> dec;
  std::vector<std::int32_t> expert, act_code;  // imitation target, deterministic action on the predicted plan
  std::vector<std::uint8_t> reached;           // per row: the plan says the long-term goal is reached
  std::vector<std::size_t> plan_all;           // 0..k-1
  mapping::MapperConfig map_config;            // the stack's (the server's vision range of the supervision)
  bool sample_goals;                           // goals drawn from the Gaussian (train, or eval with Sample)
  std::unique_ptr<policies::FbePolicy> frontier;  // GoalChoice::Frontier: its goals replace the global policy's
  bool use_pose;                               // apply the pose estimator's correction
  std::unique_ptr<nav::DepthProjector> projector;  // MapperInput::Depth: depth frame -> egocentric map
  std::vector<float> projections;              // MapperInput::Depth: round order, k x 2 x V x V

  Impl(std::size_t num_envs, const AnsConfig& c, const mapping::MapperConfig& map)
      : config((c.validate(), c)),
        arch(networks::Arch::by_name(c.arch)),
        device(networks::default_device()),
        aggregator([&] {
          mapping::MapperConfig m = map;
          require(std::abs(m.projection.cell_m - arch.cell_m) < 1e-12, "ans: the map's cell size differs from the arch's");
          m.projection.vision_range = arch.vision_range;
          m.bilinear = true;  // as the reference's grid_sample
          return m;
        }()),
        planner([&] {
          // PointGoal: the planner drives on until well inside the stop radius, so the stop (by the estimate) comes
          // first rather than a "reached" at the planner's 0.25 m, outside the 0.2 m of success.
          planning::PlannerConfig p = c.planner;
          if (c.mode == Mode::Eval && c.eval_goals == GoalChoice::Point)
            p.goal_radius_m = std::min(p.goal_radius_m, 0.5 * c.point_stop_radius_m);
          return p;
        }()),
        gspec(GlobalInputSpec::for_map(map.map_size, arch.global.G)),
        n(num_envs),
        S(arch.frame_size),
        V(arch.vision_range),
        G(arch.global.G),
        H(arch.local.hidden),
        weights(arch, device, c.seed),
        map_config(map),
        sample_goals(c.mode == Mode::Train || c.eval_goals == GoalChoice::Sample),
        use_pose(c.pose_estimator) {
    require(n >= 1, "ans: no environments");
    if (c.mapper_input == networks::MapperInput::Depth) {
      nav::ProjectionConfig pc = map.projection;
      pc.vision_range = V;
      pc.cell_m = arch.cell_m;
      projector = std::make_unique<nav::DepthProjector>(pc);
      projections.assign(n * 2 * V * V, 0.0f);
    }
    if (c.mode == Mode::Eval && c.eval_goals == GoalChoice::Frontier) {
      policies::FbeConfig fc;
      fc.planner = c.planner;
      fc.goal_interval_steps = c.goal_interval_steps;
      frontier = std::make_unique<policies::FbePolicy>(num_envs, fc);
    }
    const auto f = torch::TensorOptions().dtype(torch::kFloat32).device(device);
    const std::int64_t N = static_cast<std::int64_t>(n);
    ego_prev = torch::zeros({N, 2, V, V}, f);
    hidden = torch::zeros({N, H}, f);
    rgb_u8 = torch::zeros({N, S, S, 3}, torch::kUInt8);
    global_u8 = torch::zeros({N, 8, G, G}, torch::kUInt8);
    preds.assign(n * 2 * V * V, 0.0f);
    round_row.assign(n, -1);
    envs.resize(n);
    steps_out.resize(n);
    globals_out.resize(n);
    for (auto* v : {&idx_a, &idx_b, &idx_c, &bins, &orient}) v->reserve(3 * n);
    odo.reserve(3 * n);
    correction.reserve(3 * n);
    bins_f.reserve(n);
    dec.reserve(n);
    expert.resize(n);
    act_code.resize(n);
    reached.reserve(n);
    plan_all.reserve(n);
    for (Env& e : envs) e.pending.maps.assign(8 * static_cast<size_t>(G) * G, 0);
  }

  std::span<float> pred(std::size_t env) { return {preds.data() + env * 2 * V * V, static_cast<size_t>(2 * V * V)}; }

  // Completes env's pending decision into globals_out (reward = newly covered m2 since the decision).
  void complete_decision(Env& e, double covered_m2, bool done) {
    if (!e.has_pending) return;
    e.pending.reward = static_cast<float>(config.reward_per_m2 * (covered_m2 - e.covered_at_decision));
    e.pending.done = done;
    GlobalSample& out = globals_out[globals_count++];
    std::swap(out, e.pending);  // buffers swap: nothing allocates
    if (e.pending.maps.size() != out.maps.size()) e.pending.maps.assign(out.maps.size(), 0);
    e.has_pending = false;
  }

  void perceive(std::span<const std::size_t> env_ids, std::span<const policies::AgentObservation> obs,
                std::span<Pose2> T, std::span<mapping::MapState> maps, const policies::ParallelFor& parallel);
  void act(std::span<const std::size_t> env_ids, std::span<const policies::PolicyInput> in,
           std::span<motion::Action> out, const policies::ParallelFor& parallel);
  // Global decisions for the rows listed in dec; planner (+ expert, local bins) for the given rows.
  void decide(std::span<const std::size_t> env_ids, std::span<const policies::PolicyInput> in,
              const policies::ParallelFor& parallel);
  void plan_rows(std::span<const std::size_t> env_ids, std::span<const policies::PolicyInput> in,
                 std::span<const std::size_t> rows, const policies::ParallelFor& parallel);
  void flush();
};

}  // namespace ans::learned
