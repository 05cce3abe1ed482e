// The learned agent's Neural SLAM half of a round: one batched mapper / pose-estimator call, then per-env
// aggregation into the maps and the SLAM samples.
#include "agent/learned/ans_agent_impl.h"

namespace ans::learned {

using namespace detail;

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
    if (projector && o.depth_m.size() != static_cast<std::size_t>(projector->config().width) *
                                             projector->config().height)
      throw Error("ans: env " + std::to_string(env_ids[r]) + ": --mapper-input depth needs a " +
                  std::to_string(projector->config().width) + " x " + std::to_string(projector->config().height) +
                  " depth frame (the map's camera), got " + std::to_string(o.depth_m.size()) + " values");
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
    // The local policy reads this round's frames (act) in both modes.
    frames = networks::frames_to_tensor(rgb_u8.narrow(0, 0, k), device, /*channels_last=*/true);
    torch::Tensor ego;
    if (projector) {
      // Timed as network math: it replaces the mapper.
      const std::size_t cells2 = 2 * static_cast<std::size_t>(V) * V;
      parallel(round_k, [&](std::size_t r) {
        projector->project(obs[r].depth_m, {projections.data() + r * cells2, cells2});
      });
      ego = torch::from_blob(projections.data(), {k, 2, V, V}, torch::kFloat32).to(device, /*copy=*/true);
    } else {
      ego = slam->mapper(frames);
    }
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
      // ExpertFrame::Estimate: T_map_expert = T[env], the frame the local policy's bins are measured in.
      const Pose2 T_world_expert =
          config.expert_frame == ExpertFrame::Estimate ? e.T_world_map * T[env] : o.T_world_agent;
      e.expert->observe(env, o.step, o.proj_bits, e.T_world_map, T_world_expert, e.last_action);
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
    if (sink != nullptr && config.step_samples) {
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

}  // namespace ans::learned
