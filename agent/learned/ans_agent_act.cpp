// The learned agent's policy half of a round: global decisions every goal_interval_steps (one batched call),
// planning per env, then one batched local-policy call (or the deterministic planner action).
#include "agent/learned/ans_agent_impl.h"

namespace ans::learned {

using namespace detail;

void AnsAgent::Impl::act(std::span<const std::size_t> env_ids, std::span<const policies::PolicyInput> in,
                         std::span<motion::Action> out, const policies::ParallelFor& parallel) {
  const std::size_t k = env_ids.size();
  for (std::size_t j = 0; j < k; ++j)
    if (round_row[env_ids[j]] < 0 || in[j].obs == nullptr || in[j].map == nullptr)
      throw Error("ans: env " + std::to_string(env_ids[j]) +
                  " acted without this round's observation (use the agent as the stack's perception too)");
  // Global decisions: every goal_interval_steps steps (and at an episode's first step).
  dec.clear();
  const bool point = config.mode == Mode::Eval && config.eval_goals == GoalChoice::Point;
  for (std::size_t j = 0; j < k; ++j) {
    Env& e = envs[env_ids[j]];
    if (point) {  // PointGoal: the episode's goal replaces the global policy
      if (!in[j].goal)
        throw Error("ans: env " + std::to_string(env_ids[j]) + ": --global-goals point needs PointGoal episodes");
      e.goal = *in[j].goal;
      e.has_goal = true;
      continue;
    }
    if (!e.has_goal || e.steps_since_goal >= config.goal_interval_steps) dec.push_back(j);
  }
  decide(env_ids, in, parallel);
  // The ablation without the global policy: FBE keeps its own long-term goal on the predicted map at the
  // estimated pose (re-chosen every goal_interval_steps, or when reached or unreachable), and it replaces the
  // network's goal at every step.
  if (frontier) {
    for (std::size_t j = 0; j < k; ++j) {
      frontier->act(env_ids[j], in[j]);
      if (const auto g = frontier->long_term_goal(env_ids[j])) envs[env_ids[j]].goal = *g;
    }
  }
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
  if (point) {
    for (std::size_t j = 0; j < k; ++j) {
      const Pose2& p = in[j].T_map_agent;
      const Eigen::Vector2d& g = envs[env_ids[j]].goal;
      if (reached[j] || std::hypot(p.x - g.x(), p.y - g.y()) <= config.point_stop_radius_m)
        out[j] = motion::Action::Stop;
    }
  }
  for (std::size_t j = 0; j < k; ++j) {
    Env& e = envs[env_ids[j]];
    ++e.steps_since_goal;
    e.last_action = out[j];
    timing.expert_ms += e.expert_ms;
    e.expert_ms = 0.0;
    if (sink != nullptr && config.step_samples) {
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

}  // namespace ans::learned
