// The learned agent's round: Neural SLAM (update), then global / local policies (act_batch), each one batched
// network call; per-env work (aggregation, planning, samples) runs on the stack's pool.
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
#include "common/error.h"
#include "common/files.h"
#include "common/log.h"
#include "common/rng.h"

namespace ans::learned {

namespace {
using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t) { return std::chrono::duration<double, std::milli>(Clock::now() - t).count(); }

std::int32_t to_code(planning::LocalAction a) {
  switch (a) {
    case planning::LocalAction::Forward: return 0;
    case planning::LocalAction::TurnLeft: return 1;
    case planning::LocalAction::TurnRight: return 2;
    case planning::LocalAction::Stop: break;
  }
  return 1;  // exploration never stops: a reached goal means look around until the next decision
}

torch::Tensor index_tensor(const std::vector<std::int64_t>& v, const torch::Device& d) {
  return torch::from_blob(const_cast<std::int64_t*>(v.data()), {static_cast<std::int64_t>(v.size())}, torch::kInt64)
      .to(d);
}
}  // namespace

void AnsConfig::validate() const {
  networks::Arch::by_name(arch);
  require(goal_interval_steps >= 1, "ans: goal_interval_steps must be >= 1");
  require(reward_per_m2 >= 0.0, "ans: reward_per_m2 must be >= 0");
  planner.validate();
}

Mode parse_mode(std::string_view s) {
  if (s == "train") return Mode::Train;
  if (s == "eval") return Mode::Eval;
  throw Error("ans: mode '" + std::string(s) + "' is not train or eval");
}

GoalChoice parse_goal_choice(std::string_view s) {
  if (s == "sample") return GoalChoice::Sample;
  if (s == "mean") return GoalChoice::Mean;
  throw Error("ans: global goals '" + std::string(s) + "' is not sample or mean");
}

LocalMode parse_local_mode(std::string_view s) {
  if (s == "network") return LocalMode::Network;
  if (s == "deterministic") return LocalMode::Deterministic;
  throw Error("ans: local policy '" + std::string(s) + "' is not network or deterministic");
}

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
  bool use_pose;                               // apply the pose estimator's correction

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
        planner(c.planner),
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

void AnsAgent::Impl::perceive(std::span<const std::size_t> env_ids, std::span<const policies::AgentObservation> obs,
                              std::span<Pose2> T, std::span<mapping::MapState> maps,
                              const policies::ParallelFor& parallel) {
  round_start = Clock::now();
  weights.swap_pending();
  std::fill(round_row.begin(), round_row.end(), -1);
  round_k = env_ids.size();
  round_net_ms = 0.0;
  globals_count = 0;
  if (round_k == 0) return;
  const std::int64_t k = static_cast<std::int64_t>(round_k);
  std::uint8_t* staging = rgb_u8.data_ptr<std::uint8_t>();
  const std::size_t frame_bytes = static_cast<std::size_t>(S) * S * 3;
  for (std::size_t r = 0; r < round_k; ++r) {
    const policies::AgentObservation& o = obs[r];
    round_row[env_ids[r]] = static_cast<int>(r);
    if (o.rgb.empty() || o.width != o.height || o.rgb.size() != static_cast<std::size_t>(o.width) * o.height * 3)
      throw Error("ans: env " + std::to_string(env_ids[r]) + " has no square RGB frame (" + std::to_string(o.width) +
                  " x " + std::to_string(o.height) + ")");
  }
  parallel(round_k, [&](std::size_t r) {
    downscale_rgb(obs[r].rgb, obs[r].width, {staging + r * frame_bytes, frame_bytes}, S);
  });

  // Network math: the mapper for every env, the pose estimator for those past their first frame.
  const auto t_net = Clock::now();
  correction.assign(3 * round_k, 0.0f);
  {
    torch::NoGradGuard no_grad;
    networks::NeuralSlam& slam = weights.slam;
    frames = networks::frames_to_tensor(rgb_u8.narrow(0, 0, k), device, /*channels_last=*/true);
    const torch::Tensor ego = slam->mapper(frames);
    idx_a.clear(), idx_b.clear(), idx_c.clear(), odo.clear();
    for (std::size_t r = 0; r < round_k; ++r) {
      idx_c.push_back(static_cast<std::int64_t>(env_ids[r]));
      if (obs[r].step == 0 || !use_pose) continue;
      idx_a.push_back(static_cast<std::int64_t>(r));
      idx_b.push_back(static_cast<std::int64_t>(env_ids[r]));
      odo.insert(odo.end(), {static_cast<float>(obs[r].odometry.x), static_cast<float>(obs[r].odometry.y),
                             static_cast<float>(obs[r].odometry.theta)});
    }
    if (!idx_a.empty()) {
      const std::int64_t m = static_cast<std::int64_t>(idx_a.size());
      const torch::Tensor odometry = torch::from_blob(odo.data(), {m, 3}, torch::kFloat32).to(device);
      const torch::Tensor prev = ego_prev.index_select(0, index_tensor(idx_b, device));
      const torch::Tensor prev_in_curr = networks::warp_ego_to_current(prev, odometry, arch.cell_m);
      const torch::Tensor corr =
          slam->pose(ego.index_select(0, index_tensor(idx_a, device)), prev_in_curr).to(torch::kCPU).contiguous();
      const float* c = corr.data_ptr<float>();
      for (std::int64_t j = 0; j < m; ++j)
        for (int d = 0; d < 3; ++d) correction[3 * idx_a[j] + d] = c[3 * j + d];
    }
    ego_prev.index_copy_(0, index_tensor(idx_c, device), ego);
    const torch::Tensor ego_cpu = ego.to(torch::kCPU).contiguous();
    const float* p = ego_cpu.data_ptr<float>();
    for (std::size_t r = 0; r < round_k; ++r)
      std::memcpy(pred(env_ids[r]).data(), p + r * 2 * V * V, sizeof(float) * 2 * V * V);
  }
  const double slam_ms = ms_since(t_net);
  round_net_ms += slam_ms;
  timing.slam_ms += slam_ms;

  const std::uint64_t version = weights.max_version();
  const nav::GridSpec spec = aggregator.map_spec();
  parallel(round_k, [&](std::size_t r) {
    const std::size_t env = env_ids[r];
    const policies::AgentObservation& o = obs[r];
    Env& e = envs[env];
    if (o.step > 0) {
      const Pose2 change =
          corrected_pose_change(o.odometry, correction[3 * r], correction[3 * r + 1], correction[3 * r + 2]);
      T[env] = T[env] * change;
      // An untrained pose estimator can walk the estimate off the map: keep it on the map (as the reference
      // clips the agent's cell), so the planner always has a start cell.
      const double lo = spec.origin.x() + spec.cell_m, hi = spec.origin.x() + (spec.width - 1) * spec.cell_m;
      const double lo_y = spec.origin.y() + spec.cell_m, hi_y = spec.origin.y() + (spec.height - 1) * spec.cell_m;
      T[env].x = std::clamp(T[env].x, lo, hi);
      T[env].y = std::clamp(T[env].y, lo_y, hi_y);
      e.T_map_odom = e.T_map_odom * o.odometry;
    }
    e.step = o.step;
    aggregator.aggregate(maps[env], pred(env), T[env]);
    if (o.has_supervision) {
      const auto t_expert = Clock::now();
      if (!e.expert) e.expert = std::make_unique<GroundTruthExpert>(map_config, config.planner);
      e.expert->observe(env, o.step, o.proj_bits, e.T_world_map, o.T_world_agent, e.last_action);
      e.expert_ms = ms_since(t_expert);
    } else if (e.expert) {
      e.expert->invalidate();
    }
    const Eigen::Vector2i c = spec.cell_of(T[env].x, T[env].y);
    if (spec.contains(c.x(), c.y())) e.visited.data[spec.index(c.x(), c.y())] = 1;
    const auto now = Clock::now();
    if (e.timed) e.step_ms += std::chrono::duration<double, std::milli>(now - e.last_round).count();
    e.last_round = now;
    e.timed = true;
    if (sink != nullptr) {
      StepSample& s = steps_out[r];
      s.env = static_cast<std::uint32_t>(env);
      s.episode = e.episode;
      s.step = o.step;
      s.rgb.assign(staging + r * frame_bytes, staging + (r + 1) * frame_bytes);
      s.odometry = o.odometry;
      s.has_supervision = o.has_supervision;
      if (o.has_supervision) {
        s.proj_bits.assign(o.proj_bits.begin(), o.proj_bits.end());
        s.true_change = o.true_change;
      } else {
        s.proj_bits.clear();
        s.true_change = Pose2{};
      }
      s.local_bins = {0, 0, 0};
      s.expert_action = -1;
      s.weights_version = version;
    }
    if (o.done) {
      EpisodeSummary& sum = e.summary;
      sum.env = static_cast<std::uint32_t>(env);
      sum.episode = e.episode;
      sum.steps = o.step;
      sum.covered_m2 = o.covered_m2;
      sum.coverage_ratio = o.coverage_ratio;
      const Pose2 est = e.T_world_map * T[env], dr = e.T_world_map * e.T_map_odom;
      sum.pose_error_m = std::hypot(est.x - o.T_world_agent.x, est.y - o.T_world_agent.y);
      sum.odometry_error_m = std::hypot(dr.x - o.T_world_agent.x, dr.y - o.T_world_agent.y);
      sum.weights_version = version;
      e.finished = true;
    }
  });
  for (std::size_t r = 0; r < round_k; ++r)
    if (obs[r].done) complete_decision(envs[env_ids[r]], obs[r].covered_m2, /*done=*/true);
}

void AnsAgent::Impl::act(std::span<const std::size_t> env_ids, std::span<const policies::PolicyInput> in,
                         std::span<motion::Action> out, const policies::ParallelFor& parallel) {
  const std::size_t k = env_ids.size();
  for (std::size_t j = 0; j < k; ++j)
    if (round_row[env_ids[j]] < 0 || in[j].obs == nullptr || in[j].map == nullptr)
      throw Error("ans: env " + std::to_string(env_ids[j]) +
                  " acted without this round's observation (use the agent as the stack's perception too)");
  // Global decisions: every goal_interval_steps steps (and at an episode's first step).
  dec.clear();
  for (std::size_t j = 0; j < k; ++j) {
    Env& e = envs[env_ids[j]];
    if (!e.has_goal || e.steps_since_goal >= config.goal_interval_steps) dec.push_back(j);
  }
  decide(env_ids, in, parallel);
  bins.assign(3 * k, 0);
  reached.assign(k, 0);
  plan_all.resize(k);
  for (std::size_t j = 0; j < k; ++j) plan_all[j] = j;
  plan_rows(env_ids, in, plan_all, parallel);
  // A reachable goal reached before the next decision: a new decision now rather than turning in place until the
  // schedule's next one (docs/LEARNING.md "Agent", a deviation from the reference). Not for the cell substituted
  // for an unreachable goal: early in training the predicted map is all obstacle, the substitute is the agent's own
  // cell, and a decision every round would follow (and flood PPO with one-step decisions).
  if (config.new_goal_when_reached) {
    dec.clear();
    for (std::size_t j = 0; j < k; ++j)
      if (reached[j] && envs[env_ids[j]].steps_since_goal > 0 && !in[j].obs->done) dec.push_back(j);
    if (!dec.empty()) {
      timing.early_decisions += dec.size();
      decide(env_ids, in, parallel);
      plan_rows(env_ids, in, dec, parallel);
    }
  }

  if (config.local == LocalMode::Network && k > 0) {
    const auto t_net = Clock::now();
    torch::NoGradGuard no_grad;
    idx_a.clear(), idx_b.clear(), bins_f.clear();
    for (std::size_t j = 0; j < k; ++j) {
      idx_a.push_back(round_row[env_ids[j]]);
      idx_b.push_back(static_cast<std::int64_t>(env_ids[j]));
      bins_f.push_back(in[j].obs->step == 0 ? 0.0f : 1.0f);
    }
    const std::int64_t K = static_cast<std::int64_t>(k);
    const torch::Tensor envs_t = index_tensor(idx_b, device);
    const torch::Tensor rgb = idx_a.size() == round_k && std::is_sorted(idx_a.begin(), idx_a.end()) &&
                                      idx_a.front() == 0
                                  ? frames
                                  : frames.index_select(0, index_tensor(idx_a, device));
    const torch::Tensor b = torch::from_blob(bins.data(), {K, 3}, torch::kInt64).to(device);
    const torch::Tensor masks = torch::from_blob(bins_f.data(), {K}, torch::kFloat32).to(device);
    const networks::LocalPolicyOutput lo = weights.local->forward(rgb, b, hidden.index_select(0, envs_t), masks);
    hidden.index_copy_(0, envs_t, lo.hidden);
    const torch::Tensor choice = lo.logits.argmax(1).to(torch::kCPU).contiguous();
    const std::int64_t* c = choice.data_ptr<std::int64_t>();
    for (std::size_t j = 0; j < k; ++j) out[j] = static_cast<motion::Action>(std::clamp<std::int64_t>(c[j], 0, 2));
    const double local_ms = ms_since(t_net);
    round_net_ms += local_ms;
    timing.local_ms += local_ms;
  } else {
    for (std::size_t j = 0; j < k; ++j) out[j] = static_cast<motion::Action>(act_code[j]);
  }
  for (std::size_t j = 0; j < k; ++j) {
    Env& e = envs[env_ids[j]];
    ++e.steps_since_goal;
    e.last_action = out[j];
    timing.expert_ms += e.expert_ms;
    e.expert_ms = 0.0;
    if (sink != nullptr) {
      StepSample& s = steps_out[round_row[env_ids[j]]];
      s.local_bins = {static_cast<std::int32_t>(bins[3 * j]), static_cast<std::int32_t>(bins[3 * j + 1]),
                      static_cast<std::int32_t>(bins[3 * j + 2])};
      s.expert_action = expert[j];
    }
  }
  flush();
}

// Global decisions for the rows in dec (completes each env's pending decision first).
void AnsAgent::Impl::decide(std::span<const std::size_t> env_ids, std::span<const policies::PolicyInput> in,
                            const policies::ParallelFor& parallel) {
  for (const std::size_t j : dec) complete_decision(envs[env_ids[j]], in[j].obs->covered_m2, /*done=*/false);
  const std::size_t GG8 = 8 * static_cast<std::size_t>(G) * G;
  const nav::GridSpec spec = aggregator.map_spec();
  if (!dec.empty()) {
    std::uint8_t* staging = global_u8.data_ptr<std::uint8_t>();
    orient.assign(dec.size(), 0);
    parallel(dec.size(), [&](std::size_t d) {
      const std::size_t j = dec[d];
      Env& e = envs[env_ids[j]];
      const Pose2& p = in[j].T_map_agent;
      e.corner = build_global_input(gspec, *in[j].map, e.visited, spec.cell_of(p.x, p.y), e.pending.maps);
      std::memcpy(staging + d * GG8, e.pending.maps.data(), GG8);
      orient[d] = networks::angle_bin(rad2deg(p.theta)) % arch.global.orientation_bins;
    });
    const auto t_net = Clock::now();
    torch::Tensor mean, value, log_std;
    {
      torch::NoGradGuard no_grad;
      const std::int64_t D = static_cast<std::int64_t>(dec.size());
      const torch::Tensor maps = global_u8.narrow(0, 0, D).to(device).to(torch::kFloat32).div_(255.0f);
      const torch::Tensor ob = torch::from_blob(orient.data(), {D}, torch::kInt64).to(device);
      const networks::GlobalPolicyOutput g = weights.global->forward(maps, ob);
      mean = g.mean.to(torch::kCPU).contiguous();
      value = g.value.to(torch::kCPU).contiguous();
      log_std = g.log_std.to(torch::kCPU).contiguous();
    }
    const double global_ms = ms_since(t_net);
    round_net_ms += global_ms;
    timing.global_ms += global_ms;
    const float* m = mean.data_ptr<float>();
    const float* v = value.data_ptr<float>();
    const float* ls = log_std.data_ptr<float>();
    const std::uint64_t version = weights.max_version();
    for (std::size_t d = 0; d < dec.size(); ++d) {
      const std::size_t j = dec[d];
      Env& e = envs[env_ids[j]];
      float a[2];
      double log_prob = 0.0;
      for (int i = 0; i < 2; ++i) {
        const double sd = std::exp(static_cast<double>(ls[i]));
        double eps = 0.0;
        if (sample_goals) eps = std::normal_distribution<double>(0.0, 1.0)(e.rng);
        a[i] = static_cast<float>(m[2 * d + i] + sd * eps);
        log_prob += -0.5 * eps * eps - ls[i] - 0.5 * std::log(2.0 * kPi);
      }
      GlobalSample& s = e.pending;
      s.env = static_cast<std::uint32_t>(env_ids[j]);
      s.episode = e.episode;
      s.decision = e.decision++;
      s.G = G;
      s.orientation_bin = static_cast<std::int32_t>(orient[d]);
      s.action = {a[0], a[1]};
      s.log_prob = static_cast<float>(log_prob);
      s.value = v[d];
      s.reward = 0.0f;
      s.done = false;
      s.weights_version = version;
      e.has_pending = true;
      e.covered_at_decision = in[j].obs->covered_m2;
      e.goal = goal_from_action(gspec, spec, e.corner, a[0], a[1]);
      e.has_goal = true;
      e.steps_since_goal = 0;
    }
  }
}

void AnsAgent::Impl::plan_rows(std::span<const std::size_t> env_ids, std::span<const policies::PolicyInput> in,
                               std::span<const std::size_t> rows, const policies::ParallelFor& parallel) {
  // Planner to the short-term goal on the predicted map (the local policy's inputs, the deterministic policy's
  // action); the imitation target plans toward it on the ground truth from the true pose (expert.h), per env.
  parallel(rows.size(), [&](std::size_t r) {
    const std::size_t j = rows[r];
    Env& e = envs[env_ids[j]];
    const planning::PlanResult plan = planner.plan(e.planner, in[j].map->obstacle.data, in[j].T_map_agent, e.goal);
    act_code[j] = to_code(planning::deterministic_action(plan, planner.config()));
    reached[j] = plan.goal_reached && plan.goal_reachable ? 1 : 0;
    expert[j] = -1;
    if (e.expert && e.expert->valid()) {
      const auto t_expert = Clock::now();
      expert[j] = e.expert->action(plan.short_term_goal);
      e.expert_ms += ms_since(t_expert);
    }
    bins[3 * j] = networks::angle_bin(plan.angle_deg) % arch.local.angle_bins;
    bins[3 * j + 1] = std::min(networks::distance_bin(plan.distance_m), arch.local.distance_bins - 1);
    bins[3 * j + 2] = arch.local.time_bins > 0 ? networks::time_bin(e.steps_since_goal, arch.local.time_bins) : 0;
  });

}

void AnsAgent::Impl::flush() {
  ++timing.rounds;
  timing.env_steps += round_k;
  timing.network_ms += round_net_ms;
  timing.agent_ms += round_k > 0 ? ms_since(round_start) : 0.0;
  for (std::size_t env = 0; env < n; ++env) {
    if (round_row[env] < 0) continue;
    Env& e = envs[env];
    e.net_ms += round_net_ms;
    if (!e.finished) continue;
    e.finished = false;
    e.summary.network_ms = e.net_ms;
    e.summary.step_ms = e.step_ms;
    if (sink != nullptr) sink->on_episode(e.summary);
  }
  if (sink != nullptr && round_k > 0)
    sink->on_round(std::span<const StepSample>(steps_out.data(), round_k),
                   std::span<const GlobalSample>(globals_out.data(), globals_count));
  globals_count = 0;
  std::fill(round_row.begin(), round_row.end(), -1);
  round_k = 0;
}

AnsAgent::AnsAgent(std::size_t num_envs, const AnsConfig& config, const mapping::MapperConfig& map)
    : Policy(num_envs), impl_(std::make_unique<Impl>(num_envs, config, map)) {}

AnsAgent::~AnsAgent() = default;

void AnsAgent::reset(std::size_t env, const nav::GridSpec& map, std::uint64_t seed) {
  Impl::Env& e = impl_->envs.at(env);
  const nav::GridSpec s = impl_->aggregator.map_spec();
  require(map.width == s.width && map.height == s.height && std::abs(map.cell_m - s.cell_m) < 1e-12,
          "ans: the stack's map differs from the agent's map config");
  impl_->planner.reset(e.planner, map);
  if (e.visited.data.size() != static_cast<std::size_t>(map.size())) e.visited = nav::Grid<std::uint8_t>(map, 0);
  e.visited.spec = map;
  std::fill(e.visited.data.begin(), e.visited.data.end(), std::uint8_t{0});
  e.rng = make_rng(seed, 0x414e53);
  e.has_goal = e.has_pending = e.finished = false;
  e.steps_since_goal = e.decision = e.step = 0;
}

void AnsAgent::reset(std::size_t env, const policies::EpisodeStart& episode) {
  Impl::Env& e = impl_->envs.at(env);
  e.episode = impl_->next_episode++;
  e.T_world_map = episode.T_world_map;
  e.T_map_odom = Pose2{};
  e.net_ms = e.step_ms = 0.0;
  e.timed = false;
  e.last_action = motion::Action::TurnLeft;
  if (e.expert) e.expert->reset();
  torch::NoGradGuard no_grad;
  impl_->ego_prev[static_cast<std::int64_t>(env)].zero_();
  impl_->hidden[static_cast<std::int64_t>(env)].zero_();
}

void AnsAgent::observe(std::size_t env, const Pose2& before, const Pose2& after, motion::Action action) {
  impl_->planner.observe_motion(impl_->envs.at(env).planner, before, after, action == motion::Action::Forward);
}

motion::Action AnsAgent::act(std::size_t env, const policies::PolicyInput& in) {
  motion::Action a = motion::Action::TurnLeft;
  act_batch(std::span<const std::size_t>(&env, 1), std::span<const policies::PolicyInput>(&in, 1),
            std::span<motion::Action>(&a, 1), [](std::size_t count, const std::function<void(std::size_t)>& body) {
              for (std::size_t k = 0; k < count; ++k) body(k);
            });
  return a;
}

void AnsAgent::act_batch(std::span<const std::size_t> envs, std::span<const policies::PolicyInput> in,
                         std::span<motion::Action> out, const policies::ParallelFor& parallel) {
  impl_->act(envs, in, out, parallel);
}

std::optional<Eigen::Vector2d> AnsAgent::long_term_goal(std::size_t env) const {
  const Impl::Env& e = impl_->envs.at(env);
  return e.has_goal ? std::optional<Eigen::Vector2d>(e.goal) : std::nullopt;
}

void AnsAgent::update(std::span<const std::size_t> envs, std::span<const policies::AgentObservation> obs,
                      std::span<Pose2> T_map_agent, std::span<mapping::MapState> maps,
                      const policies::ParallelFor& parallel) {
  impl_->perceive(envs, obs, T_map_agent, maps, parallel);
}

void AnsAgent::set_sink(SampleSink* sink) { impl_->sink = sink; }
bool AnsAgent::apply_weights(const std::string& model, std::uint64_t version, const std::string& bytes) {
  return impl_->weights.apply(model, version, bytes);
}
void AnsAgent::load_weights_dir(const std::string& dir) {
  impl_->weights.load_dir(dir);
  const std::filesystem::path verdict = std::filesystem::path(dir) / "slam_pose.json";
  if (!impl_->config.pose_estimator || !impl_->config.pose_if_better || !std::filesystem::exists(verdict)) return;
  const nlohmann::json j = read_json_file(verdict);
  const auto number = [&](const char* key) {
    if (!j.contains(key) || !j[key].is_number())
      throw Error("weights: " + verdict.string() + " has no number '" + key + "'");
    return j[key].get<double>();
  };
  const double pose = number("heldout_pose_mse"), odometry = number("heldout_odometry_mse");
  // Episode ends, when the trainer saw any: a biased estimator can beat odometry per step and still drift further.
  const bool episodes = j.contains("episode_pose_error_m");
  const double ep_pose = episodes ? number("episode_pose_error_m") : 0.0;
  const double ep_odometry = episodes ? number("episode_odometry_error_m") : 0.0;
  impl_->use_pose = pose < odometry && (!episodes || ep_pose < ep_odometry);
  // A warning when it is off: the run then differs from the reference's always-on correction.
  log::emit(impl_->use_pose ? log::Level::Info : log::Level::Warn, "ans", "pose estimator: held-out MSE ", pose,
            " vs raw odometry ", odometry,
            episodes ? ", episode-end error " + std::to_string(ep_pose) + " vs " + std::to_string(ep_odometry) + " m"
                     : std::string(),
            " (", verdict.string(),
            impl_->use_pose ? "): applying its correction" : "): not better, using raw odometry");
}

bool AnsAgent::pose_correction_used() const { return impl_->use_pose; }
void AnsAgent::save_weights_dir(const std::string& dir) const { impl_->weights.save_dir(dir); }
std::string AnsAgent::weights_bytes(const std::string& model) const { return impl_->weights.bytes(model); }
std::uint64_t AnsAgent::weights_version(const std::string& model) const { return impl_->weights.version(model); }
const AnsConfig& AnsAgent::config() const { return impl_->config; }
int AnsAgent::frame_size() const { return impl_->S; }
int AnsAgent::vision_range() const { return impl_->V; }
int AnsAgent::global_size() const { return impl_->G; }
std::span<const float> AnsAgent::prediction(std::size_t env) const { return impl_->pred(env); }
const AnsTiming& AnsAgent::timing() const { return impl_->timing; }

}  // namespace ans::learned
