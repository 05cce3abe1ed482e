#include "trainer/learner.h"

#include <nlohmann/json.hpp>

#include <torch/torch.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <deque>
#include <fstream>
#include <map>
#include <sstream>

#include "agent/networks/modules.h"
#include "common/error.h"
#include "common/log.h"
#include "common/rng.h"
#include "server/service/observation_codec.h"
#include "trainer/checkpoint.h"
#include "trainer/gradient_sync.h"
#include "trainer/imitation.h"
#include "trainer/metrics.h"
#include "trainer/ppo.h"
#include "trainer/slam_update.h"
#include "trainer/streams.h"

namespace ans::trainer {
namespace {

using Clock = std::chrono::steady_clock;

// Adds the elapsed time of a scope to a counter: the network-math share.
struct Timed {
  explicit Timed(double& s) : sum(s), t0(Clock::now()) {}
  ~Timed() { sum += std::chrono::duration<double>(Clock::now() - t0).count(); }
  double& sum;
  Clock::time_point t0;
};

struct Mean {
  double sum = 0;
  int n = 0;
  void add(double v) { sum += v, ++n; }
  double get() const { return n > 0 ? sum / n : std::nan(""); }
};

}  // namespace

void TrainerConfig::validate() const {
  networks::Arch::by_name(arch);
  require(slam_batch >= 1 && slam_updates >= 0 && slam_per_steps > 0 && max_credit >= 1,
          "trainer: --slam-batch >= 1, --slam-updates >= 0, --slam-per-steps > 0, --max-credit >= 1");
  require(slam_min_samples >= 1, "trainer: --slam-min-samples must be >= 1");
  require(local_steps >= 1 && local_batch >= 1 && local_queue >= 1, "trainer: --local-steps, --local-batch >= 1");
  require(ppo_steps >= 1 && ppo_envs >= 1 && max_staleness >= 0, "trainer: --ppo-steps, --ppo-envs >= 1, --max-staleness >= 0");
  require(ppo_epochs >= 1, "trainer: --ppo-epochs must be >= 1");
  require(obstacle_pos_weight > 0, "trainer: --obstacle-pos-weight must be positive");
  require(slam_lr > 0 && local_lr > 0 && ppo_lr > 0, "trainer: learning rates must be positive");
  require(heldout_every >= 0, "trainer: --heldout-every must be >= 0 (0: no held-out set)");
  require(heldout_max >= 1, "trainer: heldout_max must be >= 1");
}

struct Learner::Impl {
  explicit Impl(const TrainerConfig& c)
      : cfg((c.validate(), c)),
        arch(networks::Arch::by_name(c.arch)),
        device(networks::default_device()),
        slam(build_nets(), slam_config()),
        ppo(global_net, ppo_config()),
        imitation(local_net, local_config()),
        memory(memory_config(c.memory)),
        heldout(heldout_config()),
        steps(c.local_steps, c.local_queue),
        columns(c.ppo_steps),
        rng(make_rng(c.seed, 61)) {}

  // Seeded, so two trainers with one seed start from the same networks. Runs before the trainers are made.
  networks::NeuralSlam build_nets() {
    torch::manual_seed(static_cast<std::uint64_t>(cfg.seed));
    slam_net = networks::NeuralSlam(arch);
    global_net = networks::GlobalPolicyNet(arch);
    local_net = networks::LocalPolicyNet(arch);
    slam_net->to(device), global_net->to(device), local_net->to(device);
    return slam_net;
  }
  SlamUpdateConfig slam_config() const {
    SlamUpdateConfig s;
    s.lr = cfg.slam_lr;
    s.obstacle_pos_weight = cfg.obstacle_pos_weight;
    s.batch = cfg.slam_batch;
    s.depth_input = cfg.mapper_input == networks::MapperInput::Depth;
    return s;
  }
  PpoConfig ppo_config() const {
    PpoConfig p;
    p.lr = cfg.ppo_lr;
    p.epochs = cfg.ppo_epochs;
    // The reference's "auto" for ppo_envs columns, fixed, so data-parallel ranks with fewer columns of their own
    // run as many mini-batch steps.
    p.mini_batches = std::max(1, cfg.ppo_envs / 2);
    return p;
  }
  ImitationConfig local_config() const {
    ImitationConfig l;
    l.lr = cfg.local_lr;
    l.update_every = cfg.local_steps;
    return l;
  }
  SlamMemoryConfig memory_config(SlamMemoryConfig m) const {
    m.frame_size = arch.frame_size;
    m.vision_range = arch.vision_range;
    m.frames = cfg.mapper_input == networks::MapperInput::Rgb;
    return m;
  }
  SlamMemoryConfig heldout_config() const {
    SlamMemoryConfig m;
    m.frame_size = arch.frame_size;
    m.vision_range = arch.vision_range;
    m.codec = FrameCodec::Raw;
    m.frames = cfg.mapper_input == networks::MapperInput::Rgb;
    m.capacity = cfg.heldout_max;
    m.max_bytes = cfg.heldout_max * SlamMemory::raw_sample_bytes(arch.frame_size, arch.vision_range);
    return m;
  }

  std::optional<std::string> check_step(const learned::StepSample& s) const {
    const std::size_t S = arch.frame_size, V = arch.vision_range;
    if (s.rgb.size() != S * S * 3) {
      return "frame of " + std::to_string(s.rgb.size()) + " bytes, --arch " + arch.name + " needs " +
             std::to_string(S) + " x " + std::to_string(S) + " x 3";
    }
    if (s.has_supervision && s.proj_bits.size() * 8 != 2 * V * V) {
      return "ground truth of " + std::to_string(s.proj_bits.size()) + " bytes, --arch " + arch.name + " needs 2 x " +
             std::to_string(V) + " x " + std::to_string(V) + " bits";
    }
    const auto& L = arch.local;
    if (s.expert_action >= 0 &&
        (s.local_bins[0] >= L.angle_bins || s.local_bins[1] >= L.distance_bins ||
         (L.time_bins > 0 && s.local_bins[2] >= L.time_bins) || s.expert_action >= L.actions)) {
      return "local bins or expert action out of range for --arch " + arch.name;
    }
    return std::nullopt;
  }

  void on_pair(const learned::StepSample& prev, const learned::StepSample& curr) {
    const std::size_t cells = 2 * static_cast<std::size_t>(arch.vision_range) * arch.vision_range;
    gt_cells.resize(cells);
    service::codec::unpack_bits(curr.proj_bits, gt_cells);
    gt_prev_cells.clear();
    if (prev.has_supervision && prev.proj_bits.size() == curr.proj_bits.size()) {
      gt_prev_cells.resize(cells);
      service::codec::unpack_bits(prev.proj_bits, gt_prev_cells);
    } else if (cfg.mapper_input == networks::MapperInput::Depth) {
      return;  // the pose estimator needs both projections (training workers always send them)
    }
    SlamSampleView v{prev.rgb, curr.rgb, gt_cells, gt_prev_cells, curr.odometry, curr.true_change};
    const bool held = cfg.heldout_every > 0 && (counters.slam_pairs + counters.heldout_pairs) % cfg.heldout_every ==
                                                   static_cast<std::uint64_t>(cfg.heldout_every - 1);
    if (held) {
      heldout.push(v);
      ++counters.heldout_pairs;
    } else {
      memory.push(v);
      ++counters.slam_pairs;
    }
  }

  void slam_update() {
    if (memory.size() < static_cast<std::size_t>(cfg.slam_min_samples)) {  // data-parallel: this rank's is short
      Timed t(net_s);
      slam.update_empty();
      ++counters.slam_updates;
      return;
    }
    memory.sample(static_cast<std::size_t>(cfg.slam_batch), rng, batch);
    Timed t(net_s);
    const SlamLosses l = slam.update(batch);
    m_slam_total.add(l.total), m_slam_obstacle.add(l.obstacle), m_slam_explored.add(l.explored),
        m_slam_pose.add(l.pose);
    ++counters.slam_updates;
    counters.frames_trained += static_cast<std::uint64_t>(cfg.slam_batch);
  }

  void local_update() {
    std::vector<LocalSequence> seqs = steps.take(static_cast<std::size_t>(cfg.local_batch));
    if (seqs.empty()) {  // data-parallel: no sequence on this rank
      Timed timer(net_s);
      imitation.update_empty();
      ++counters.local_updates;
      return;
    }
    const int64_t T = cfg.local_steps, N = static_cast<int64_t>(seqs.size()), S = arch.frame_size;
    auto rgb = torch::empty({T, N, S, S, 3}, torch::kUInt8);
    auto bins = torch::empty({T, N, 3}, torch::kInt64);
    auto masks = torch::ones({T, N}, torch::kFloat32);
    auto targets = torch::empty({T, N}, torch::kInt64);
    auto h0 = torch::zeros({N, local_net->hidden_size()}, torch::kFloat32);
    for (int64_t n = 0; n < N; ++n) {
      const LocalSequence& q = seqs[static_cast<std::size_t>(n)];
      for (int64_t t = 0; t < T; ++t) {
        const learned::StepSample& s = q.steps[static_cast<std::size_t>(t)];
        std::memcpy(rgb[t][n].data_ptr<uint8_t>(), s.rgb.data(), s.rgb.size());
        for (int k = 0; k < 3; ++k) bins[t][n][k] = static_cast<int64_t>(s.local_bins[static_cast<std::size_t>(k)]);
        targets[t][n] = static_cast<int64_t>(s.expert_action);
      }
      if (q.reset) {
        masks[0][n] = 0.0f;
      } else if (auto it = hidden.find(q.key); it != hidden.end()) {
        h0[n].copy_(it->second);
      }
    }
    Timed timer(net_s);
    ImitationSequence seq;
    seq.rgb = networks::frames_to_tensor(rgb.reshape({T * N, S, S, 3}), device, true).reshape({T, N, 3, S, S});
    seq.bins = bins.to(device);
    seq.masks = masks.to(device);
    seq.targets = targets.to(device);
    const ImitationResult r = imitation.update(seq, h0.to(device));
    const auto h = r.hidden.cpu();
    for (int64_t n = 0; n < N; ++n) hidden[seqs[static_cast<std::size_t>(n)].key] = h[n].clone();
    m_local_loss.add(r.loss), m_local_acc.add(r.accuracy);
    ++counters.local_updates;
    counters.frames_trained += static_cast<std::uint64_t>(T * N);
  }

  void ppo_update() {
    const int T = cfg.ppo_steps, N = std::min(static_cast<int>(ready.size()), cfg.ppo_envs), G = arch.global.G;
    ++counters.ppo_updates;
    if (static_cast<int64_t>(T) * N < ppo.config().mini_batches) {  // data-parallel: nothing (enough) here
      Timed timer(net_s);
      ppo.update_empty();
      return;
    }
    std::vector<PpoColumn> cols(std::make_move_iterator(ready.begin()),
                                std::make_move_iterator(ready.begin() + N));
    ready.erase(ready.begin(), ready.begin() + N);
    Timed timer(net_s);
    RolloutStorage r(T, N, G, torch::kCPU);
    const int64_t cells = 8LL * G * G;
    auto maps_u8 = torch::zeros({T + 1, N, 8, G, G}, torch::kUInt8);
    for (int n = 0; n < N; ++n) {
      const PpoColumn& c = cols[static_cast<std::size_t>(n)];
      for (int t = 0; t <= T; ++t) {
        const learned::GlobalSample* g = t < T ? &c.steps[static_cast<std::size_t>(t)] : (c.bootstrap ? &*c.bootstrap : nullptr);
        if (g == nullptr) continue;  // ended with the episode: the state after is masked out
        std::memcpy(maps_u8[t][n].data_ptr<uint8_t>(), g->maps.data(), static_cast<std::size_t>(cells));
        r.orientation[t][n] = static_cast<int64_t>(g->orientation_bin);
        if (t == T) continue;
        r.actions[t][n][0] = g->action[0];
        r.actions[t][n][1] = g->action[1];
        r.log_probs[t][n] = g->log_prob;
        r.values[t][n] = g->value;
        r.rewards[t][n] = g->reward;
        r.masks[t + 1][n] = g->done ? 0.0f : 1.0f;
      }
    }
    r.maps.copy_(maps_u8.to(torch::kFloat32) / 255.0);
    torch::Tensor next_value;
    {
      torch::NoGradGuard no_grad;
      global_net->eval();
      next_value = global_net->forward(r.maps[T].to(device), r.orientation[T].to(device)).value.cpu();
      global_net->train();
    }
    r.compute_returns(next_value, ppo.config());
    // The storage lives on the CPU; move it for a CUDA net.
    if (device != torch::kCPU) {
      for (torch::Tensor* t : {&r.maps, &r.orientation, &r.actions, &r.log_probs, &r.values, &r.rewards, &r.masks, &r.returns})
        *t = t->to(device);
    }
    const PpoStats s = ppo.update(r);
    m_ppo_value.add(s.value_loss), m_ppo_action.add(s.action_loss), m_ppo_entropy.add(s.entropy);
    m_ppo_return.add(r.returns.slice(0, 0, T).mean().item<double>());
    counters.frames_trained += static_cast<std::uint64_t>(T * N);
  }

  // Stale: the global policy changed more than max_staleness times after the oldest weights that acted in it.
  void drop_stale() {
    if (global_changes.size() <= static_cast<std::size_t>(cfg.max_staleness)) return;
    const std::uint64_t oldest_change = global_changes.front();
    for (auto it = ready.begin(); it != ready.end();) {
      if (it->min_version < oldest_change) {
        ++counters.columns_stale;
        it = ready.erase(it);
      } else {
        ++it;
      }
    }
  }

  void evaluate_heldout(std::vector<std::pair<std::string, double>>& out) {
    if (heldout.size() == 0) return;
    std::vector<size_t> idx(std::min<size_t>(heldout.size(), 72));
    for (size_t i = 0; i < idx.size(); ++i) idx[i] = heldout.size() - 1 - i;  // newest
    SlamBatch b;
    heldout.gather(idx, b);
    MapScores obstacle, explored;
    Timed t(net_s);
    const SlamLosses l = slam.evaluate(b, &obstacle, &explored);
    out.emplace_back("heldout_slam_loss", l.total);
    out.emplace_back("heldout_pose_loss", l.pose);
    // The same MSE with no correction (raw odometry): the estimator helps only below it.
    out.emplace_back("heldout_pose_loss_odometry", l.pose_odometry);
    last_pose = {l.pose, l.pose_odometry, static_cast<double>(idx.size())};
    // Share of the held-out cells that are obstacles in the ground truth / in the thresholded prediction: how
    // sparse the target is, and whether the mapper predicts any.
    const auto share = [](const MapScores& s, std::int64_t positives) {
      const std::int64_t all = s.true_pos + s.false_pos + s.false_neg + s.true_neg;
      return all > 0 ? static_cast<double>(positives) / static_cast<double>(all) : std::nan("");
    };
    out.emplace_back("obstacle_truth_share", share(obstacle, obstacle.true_pos + obstacle.false_neg));
    out.emplace_back("obstacle_pred_share", share(obstacle, obstacle.true_pos + obstacle.false_pos));
    out.emplace_back("explored_truth_share", share(explored, explored.true_pos + explored.false_neg));
    out.emplace_back("obstacle_iou", obstacle.iou());
    out.emplace_back("obstacle_f1", obstacle.f1());
    out.emplace_back("explored_iou", explored.iou());
    out.emplace_back("explored_f1", explored.f1());
  }

  CheckpointParts parts() {
    CheckpointParts p;
    p.modules = {{"slam", slam_net.ptr().get()}, {"global", global_net.ptr().get()}, {"local", local_net.ptr().get()}};
    p.optimizers = {{"slam", &slam.optimizer()}, {"global", &ppo.optimizer()}, {"local", &imitation.optimizer()}};
    p.rng = &rng;
    return p;
  }

  TrainerConfig cfg;
  networks::Arch arch;
  torch::Device device;
  networks::NeuralSlam slam_net{nullptr};
  networks::GlobalPolicyNet global_net{nullptr};
  networks::LocalPolicyNet local_net{nullptr};
  SlamTrainer slam;
  PpoTrainer ppo;
  ImitationTrainer imitation;
  SlamMemory memory, heldout;
  StepStreams steps;
  GlobalColumns columns;
  std::vector<PpoColumn> ready;
  // Broadcast versions whose global policy differed from the one before (the first broadcast after a PPO update),
  // newest last, at most max_staleness + 1. SLAM and local updates bump the shared version too, but only these
  // changes make a column off-policy.
  std::deque<std::uint64_t> global_changes;
  std::uint64_t ppo_at_broadcast = 0;
  std::map<StreamKey, torch::Tensor> hidden;  // the trainer's GRU state per stream
  Rng rng;
  SlamBatch batch;
  std::vector<float> gt_cells, gt_prev_cells;  // a pair's ground truth, unpacked (reused)
  LearnerCounters counters;
  std::deque<std::pair<double, double>> recent_pose;  // (pose, odometry) error at the end of recent episodes, m
  // The newest held-out pose MSE of the estimator, of raw odometry, and the pairs they are over (export_weights).
  struct {
    double pose = std::nan(""), odometry = std::nan(""), pairs = 0;
  } last_pose;
  bool last_local = false;  // the last update was an imitation update (train_once alternates when behind)
  double net_s = 0;
  Mean m_slam_total, m_slam_obstacle, m_slam_explored, m_slam_pose, m_local_loss, m_local_acc, m_ppo_value,
      m_ppo_action, m_ppo_entropy, m_ppo_return;
  Mean m_cov, m_cov_ratio, m_pose_err, m_odom_err, m_ep_steps, m_worker_net_share;
};

Learner::Learner(const TrainerConfig& config) : impl_(std::make_unique<Impl>(config)) {}
Learner::~Learner() = default;

std::optional<std::string> Learner::add_step(const std::string& worker, learned::StepSample s) {
  Impl& m = *impl_;
  // A wider ground truth than the arch's (the server's V = 64 for tiny's V = 32): its near part, same cells.
  const std::size_t V = m.arch.vision_range, cells = s.proj_bits.size() * 4;  // Vs^2 = bits / 2
  if (s.has_supervision && cells > V * V) {
    const auto Vs = static_cast<std::size_t>(std::lround(std::sqrt(static_cast<double>(cells))));
    if (Vs * Vs == cells && (Vs - V) % 2 == 0)
      s.proj_bits = crop_projection_bits(s.proj_bits, static_cast<int>(Vs), static_cast<int>(V));
  }
  if (auto why = m.check_step(s)) {
    ++m.counters.rejected;
    return why;
  }
  ++m.counters.steps;
  m.counters.credit += m.cfg.slam_updates / m.cfg.slam_per_steps;
  if (m.counters.credit > m.cfg.max_credit) {
    m.counters.credit_dropped += m.counters.credit - m.cfg.max_credit;
    m.counters.credit = m.cfg.max_credit;
  }
  m.steps.add(worker, std::move(s), [&](const learned::StepSample& a, const learned::StepSample& b) { m.on_pair(a, b); });
  m.counters.pair_breaks = m.steps.stats().pair_breaks;
  m.counters.sequences_dropped = m.steps.stats().sequences_dropped;
  return std::nullopt;
}

std::optional<std::string> Learner::add_global(const std::string& worker, learned::GlobalSample g) {
  Impl& m = *impl_;
  if (g.G != m.arch.global.G) {
    ++m.counters.rejected;
    return "global sample with G = " + std::to_string(g.G) + ", --arch " + m.arch.name + " needs G = " +
           std::to_string(m.arch.global.G);
  }
  if (g.orientation_bin >= m.arch.global.orientation_bins) {
    ++m.counters.rejected;
    return "orientation bin " + std::to_string(g.orientation_bin) + " out of range";
  }
  ++m.counters.globals;
  if (std::optional<PpoColumn> c = m.columns.add(worker, std::move(g))) {
    ++m.counters.columns;
    m.ready.push_back(std::move(*c));
    m.drop_stale();
    // Bounded: keep the newest columns (2 updates' worth).
    while (m.ready.size() > 2 * static_cast<std::size_t>(m.cfg.ppo_envs)) {
      m.ready.erase(m.ready.begin());
      ++m.counters.columns_stale;
    }
  }
  m.counters.column_breaks = m.columns.stats().breaks;
  return std::nullopt;
}

void Learner::add_episode(const std::string&, const learned::EpisodeSummary& e) {
  Impl& m = *impl_;
  ++m.counters.episodes;
  m.m_cov.add(e.covered_m2), m.m_cov_ratio.add(e.coverage_ratio), m.m_pose_err.add(e.pose_error_m),
      m.m_odom_err.add(e.odometry_error_m), m.m_ep_steps.add(e.steps);
  // The newest episodes' end-of-episode pose errors (estimate vs dead-reckoned odometry) for slam_pose.json: a
  // per-step MSE below odometry's can still drift further when its errors are biased rather than zero-mean.
  if (e.weights_version > 0) {
    m.recent_pose.emplace_back(e.pose_error_m, e.odometry_error_m);
    if (m.recent_pose.size() > 16) m.recent_pose.pop_front();
  }
  if (e.step_ms > 0) m.m_worker_net_share.add(e.network_ms / e.step_ms);
}

std::uint64_t Learner::weights_digest() const {
  std::uint64_t h = 1469598103934665603ull;
  auto add = [&](const torch::Tensor& t) {
    const auto c = t.detach().cpu().contiguous();
    const auto* p = static_cast<const unsigned char*>(c.data_ptr());
    const std::size_t n = static_cast<std::size_t>(c.numel()) * c.element_size();
    for (std::size_t i = 0; i < n; ++i) h = (h ^ p[i]) * 1099511628211ull;
  };
  for (const auto& [name, module] : impl_->parts().modules) {
    for (const auto& p : module->parameters()) add(p);
    for (const auto& b : module->buffers()) add(b);
  }
  return h;
}

LearnerDue Learner::due() {
  Impl& m = *impl_;
  m.drop_stale();
  if (!m.cfg.train_local && m.steps.ready_streams() > 0) m.steps.take(m.steps.ready_streams());
  LearnerDue d;
  d.ppo_columns = static_cast<double>(m.ready.size());
  d.local_streams = static_cast<double>(m.steps.ready_streams());
  d.local_backlog = m.steps.backlog() ? 1.0 : 0.0;
  d.slam_credit = m.counters.credit;
  d.slam_ready = m.memory.size() >= static_cast<std::size_t>(m.cfg.slam_min_samples) ? 1.0 : 0.0;
  return d;
}

std::string Learner::choose(const LearnerDue& d, int world_size) const {
  const Impl& m = *impl_;
  if (m.cfg.train_global && d.ppo_columns >= m.cfg.ppo_envs) return "ppo";
  const bool slam_due = m.cfg.train_slam && d.slam_ready > 0 && d.slam_credit >= world_size;
  const bool local_due = m.cfg.train_local && d.local_streams > 0 &&
                         (d.local_streams >= m.cfg.local_batch || d.local_backlog > 0);
  // Both due means the trainer is behind: alternate. With fewer streams than local_batch a stream is always
  // backlogged then, and local updates first would take every turn (measured: 0 SLAM updates in 30 s, 2 workers).
  if (local_due && !(slam_due && m.last_local)) return "local";
  if (slam_due) return "slam";
  return "";
}

void Learner::train(const std::string& kind) {
  Impl& m = *impl_;
  if (kind == "ppo") {
    m.ppo_update();
  } else if (kind == "local") {
    m.local_update();
    m.last_local = true;
  } else if (kind == "slam") {
    // Every rank pays for the update; a rank with a smaller share of the steps goes below 0 (bounded).
    m.counters.credit = std::max(m.counters.credit - 1.0, -m.cfg.max_credit);
    m.slam_update();
    m.last_local = false;
  } else {
    require(kind.empty(), "trainer: unknown update kind '" + kind + "'");
  }
}

std::string Learner::train_once() {
  const std::string kind = choose(due(), 1);
  train(kind);
  return kind;
}

void Learner::set_gradient_sync(GradientSync* sync) {
  impl_->slam.set_sync(sync);
  impl_->imitation.set_sync(sync);
  impl_->ppo.set_sync(sync);
}

std::string Learner::shared_state() const {
  Impl& m = *impl_;
  Timed t(m.net_s);
  const CheckpointParts p = m.parts();
  torch::serialize::OutputArchive root;
  save_parts(root, p);
  const LearnerCounters& c = m.counters;
  root.write("updates", torch::tensor(std::vector<int64_t>{static_cast<int64_t>(c.slam_updates),
                                                           static_cast<int64_t>(c.local_updates),
                                                           static_cast<int64_t>(c.ppo_updates),
                                                           static_cast<int64_t>(c.version),
                                                           static_cast<int64_t>(m.ppo_at_broadcast)},
                                      torch::kInt64));
  std::ostringstream os;
  root.save_to(os);
  return os.str();
}

void Learner::adopt_shared_state(const std::string& bytes) {
  Impl& m = *impl_;
  Timed t(m.net_s);
  CheckpointParts p = m.parts();
  try {
    torch::serialize::InputArchive root;
    std::istringstream is(bytes);
    root.load_from(is, m.device);
    load_parts(root, p, "rank 0's state");
    torch::Tensor u;
    root.read("updates", u);
    u = u.cpu();
    LearnerCounters& c = m.counters;
    c.slam_updates = static_cast<std::uint64_t>(u[0].item<int64_t>());
    c.local_updates = static_cast<std::uint64_t>(u[1].item<int64_t>());
    c.ppo_updates = static_cast<std::uint64_t>(u[2].item<int64_t>());
    c.version = static_cast<std::uint64_t>(u[3].item<int64_t>());
    m.ppo_at_broadcast = static_cast<std::uint64_t>(u[4].item<int64_t>());
  } catch (const c10::Error& e) {
    throw Error(std::string("trainer: rank 0's networks do not load here (same --arch and --mapper-input on every "
                            "rank?): ") + e.what_without_backtrace());
  }
}

std::vector<std::pair<std::string, std::string>> Learner::next_weights() {
  Impl& m = *impl_;
  Timed t(m.net_s);
  ++m.counters.version;
  if (m.counters.ppo_updates > m.ppo_at_broadcast) {
    m.ppo_at_broadcast = m.counters.ppo_updates;
    m.global_changes.push_back(m.counters.version);
    while (m.global_changes.size() > static_cast<std::size_t>(m.cfg.max_staleness) + 1) m.global_changes.pop_front();
  }
  return {{"slam", networks::weights_to_bytes(*m.slam_net)},
          {"global", networks::weights_to_bytes(*m.global_net)},
          {"local", networks::weights_to_bytes(*m.local_net)}};
}

void Learner::init_weights(const std::filesystem::path& dir) {
  require(impl_->counters.slam_updates + impl_->counters.local_updates + impl_->counters.ppo_updates == 0,
          "trainer: initial weights must be loaded before any update");
  // A warm start across mapper inputs is allowed (rgb weights' policies and pose estimator fine-tune on depth
  // projections), but said.
  if (const networks::MapperInput from = networks::read_slam_info(dir.string()); from != impl_->cfg.mapper_input)
    log::info("trainer", "initial weights ", dir.string(), " were trained with --mapper-input ",
              networks::mapper_input_name(from), "; this run trains --mapper-input ",
              networks::mapper_input_name(impl_->cfg.mapper_input));
  // load() replaces the tensors' data in place, so the optimisers keep training the same parameters.
  networks::load_weights(*impl_->slam_net, (dir / "slam.pt").string());
  networks::load_weights(*impl_->global_net, (dir / "global.pt").string());
  networks::load_weights(*impl_->local_net, (dir / "local.pt").string());
}

void Learner::export_weights(const std::filesystem::path& dir) const {
  std::filesystem::create_directories(dir);
  // Written beside, then renamed: a worker reading the folder never sees half a file.
  auto put = [&](const torch::nn::Module& module, const std::string& name) {
    const auto tmp = dir / (name + ".tmp");
    networks::save_weights(module, tmp.string());
    std::filesystem::rename(tmp, dir / name);
  };
  put(*impl_->slam_net, "slam.pt");
  put(*impl_->global_net, "global.pt");
  put(*impl_->local_net, "local.pt");
  networks::write_slam_info(dir.string(), impl_->cfg.mapper_input);
  // Whether the pose estimator beat raw odometry on the held-out pairs at the last metrics record: agents loading
  // this folder use the correction only then (learned::AnsConfig::pose_if_better).
  const auto& p = impl_->last_pose;
  const auto json_path = dir / "slam_pose.json";
  if (std::isfinite(p.pose) && std::isfinite(p.odometry)) {
    nlohmann::json j = {{"heldout_pose_mse", p.pose},
                        {"heldout_odometry_mse", p.odometry},
                        {"heldout_pairs", p.pairs},
                        {"slam_updates", impl_->counters.slam_updates}};
    if (!impl_->recent_pose.empty()) {
      double pose = 0, odometry = 0;
      for (const auto& [a, b] : impl_->recent_pose) pose += a, odometry += b;
      const double n = static_cast<double>(impl_->recent_pose.size());
      j["episode_pose_error_m"] = pose / n;
      j["episode_odometry_error_m"] = odometry / n;
      j["episodes"] = impl_->recent_pose.size();
    }
    const auto tmp = dir / "slam_pose.json.tmp";
    std::ofstream(tmp) << j.dump(1) << "\n";
    std::filesystem::rename(tmp, json_path);
  } else {
    std::filesystem::remove(json_path);  // a stale verdict from an earlier run must not outlive its weights
  }
}

void Learner::save(const std::filesystem::path& dir, bool with_memory) const {
  Impl& m = *impl_;
  std::filesystem::create_directories(dir);
  CheckpointParts p = m.parts();
  const LearnerCounters& c = m.counters;
  p.counters = {{"steps", static_cast<int64_t>(c.steps)},
                {"globals", static_cast<int64_t>(c.globals)},
                {"episodes", static_cast<int64_t>(c.episodes)},
                {"rejected", static_cast<int64_t>(c.rejected)},
                {"slam_updates", static_cast<int64_t>(c.slam_updates)},
                {"local_updates", static_cast<int64_t>(c.local_updates)},
                {"ppo_updates", static_cast<int64_t>(c.ppo_updates)},
                {"slam_pairs", static_cast<int64_t>(c.slam_pairs)},
                {"heldout_pairs", static_cast<int64_t>(c.heldout_pairs)},
                {"columns", static_cast<int64_t>(c.columns)},
                {"columns_stale", static_cast<int64_t>(c.columns_stale)},
                {"version", static_cast<int64_t>(c.version)},
                {"frames_trained", static_cast<int64_t>(c.frames_trained)},
                {"credit_x1e9", std::llround(c.credit * 1e9)},
                {"credit_dropped_x1e9", std::llround(c.credit_dropped * 1e9)}};
  // A complete checkpoint is never overwritten in place: the new one is written into DIR.new, then swapped in
  // (DIR -> DIR.old, DIR.new -> DIR, DIR.old removed). A process killed at any point leaves DIR or DIR.old
  // complete (load() takes DIR.old when DIR is missing); a write error (full disk, read-only folder) throws with
  // the path and leaves DIR as it was.
  const std::filesystem::path next = dir.string() + ".new", old = dir.string() + ".old";
  std::error_code ec;
  std::filesystem::remove_all(next, ec);
  try {
    std::filesystem::create_directories(next);
    save_checkpoint((next / "checkpoint.pt").string(), p);
    networks::write_slam_info(next.string(), m.cfg.mapper_input);
    if (with_memory) {
      const auto file = next / "memory.bin";
      std::ofstream out(file, std::ios::binary);
      require(out.good(), file.string() + ": cannot open for writing");
      m.memory.save(out);
      out.flush();  // the buffered tail too: a full disk shows here, not at the destructor
      require(out.good(), file.string() + ": write failed (disk full?)");
    }
    if (std::filesystem::exists(dir)) {
      std::filesystem::remove_all(old);
      std::filesystem::rename(dir, old);
    }
    std::filesystem::rename(next, dir);
  } catch (const std::exception& e) {
    std::filesystem::remove_all(next, ec);
    const auto* fe = dynamic_cast<const std::filesystem::filesystem_error*>(&e);
    throw Error("trainer: cannot write the checkpoint " + dir.string() + ", the previous one is kept: " +
                (fe != nullptr ? fe->code().message() : std::string(e.what())));
  }
  std::filesystem::remove_all(old, ec);
}

bool Learner::checkpoint_exists(const std::filesystem::path& dir) {
  return std::filesystem::exists(dir / "checkpoint.pt") ||
         std::filesystem::exists(std::filesystem::path(dir.string() + ".old") / "checkpoint.pt");
}

void Learner::load(const std::filesystem::path& checkpoint_dir) {
  Impl& m = *impl_;
  // A save killed between its two renames leaves only DIR.old complete (save()).
  std::filesystem::path dir = checkpoint_dir;
  if (const std::filesystem::path old = dir.string() + ".old";
      !std::filesystem::exists(dir / "checkpoint.pt") && std::filesystem::exists(old / "checkpoint.pt")) {
    log::warn("trainer", "no ", (dir / "checkpoint.pt").string(), ": resuming from the previous complete checkpoint ",
              old.string());
    dir = old;
  }
  if (const networks::MapperInput saved = networks::read_slam_info(dir.string()); saved != m.cfg.mapper_input)
    throw Error("checkpoint '" + dir.string() + "': trained with --mapper-input " + networks::mapper_input_name(saved) +
                ", this trainer runs --mapper-input " + networks::mapper_input_name(m.cfg.mapper_input));
  CheckpointParts p = m.parts();
  load_checkpoint((dir / "checkpoint.pt").string(), p);
  auto get = [&](const char* k) -> int64_t {
    const auto it = p.counters.find(k);
    require(it != p.counters.end(), "checkpoint '" + (dir / "checkpoint.pt").string() + "': no counter " + k);
    return it->second;
  };
  LearnerCounters& c = m.counters;
  c = LearnerCounters{};
  c.steps = get("steps"), c.globals = get("globals"), c.episodes = get("episodes"), c.rejected = get("rejected");
  c.slam_updates = get("slam_updates"), c.local_updates = get("local_updates"), c.ppo_updates = get("ppo_updates");
  c.slam_pairs = get("slam_pairs"), c.heldout_pairs = get("heldout_pairs"), c.columns = get("columns");
  c.columns_stale = get("columns_stale"), c.version = get("version"), c.frames_trained = get("frames_trained");
  c.credit = get("credit_x1e9") / 1e9, c.credit_dropped = get("credit_dropped_x1e9") / 1e9;
  const auto mem = dir / "memory.bin";
  if (std::filesystem::exists(mem)) {
    std::ifstream in(mem, std::ios::binary);
    m.memory.load(in, "slam memory '" + mem.string() + "'");
  }
}

const LearnerCounters& Learner::counters() const { return impl_->counters; }
const SlamMemory& Learner::memory() const { return impl_->memory; }
double Learner::network_seconds() const { return impl_->net_s; }
const TrainerConfig& Learner::config() const { return impl_->cfg; }

std::vector<std::pair<std::string, double>> Learner::take_metrics() {
  Impl& m = *impl_;
  std::vector<std::pair<std::string, double>> out = {
      {"slam_loss", m.m_slam_total.get()},    {"slam_obstacle_loss", m.m_slam_obstacle.get()},
      {"slam_explored_loss", m.m_slam_explored.get()}, {"slam_pose_loss", m.m_slam_pose.get()},
      {"local_loss", m.m_local_loss.get()},   {"local_accuracy", m.m_local_acc.get()},
      {"ppo_value_loss", m.m_ppo_value.get()}, {"ppo_action_loss", m.m_ppo_action.get()},
      {"ppo_entropy", m.m_ppo_entropy.get()}, {"ppo_mean_return", m.m_ppo_return.get()},
      {"episode_covered_m2", m.m_cov.get()},  {"episode_coverage_ratio", m.m_cov_ratio.get()},
      {"episode_pose_error_m", m.m_pose_err.get()}, {"episode_odometry_error_m", m.m_odom_err.get()},
      {"episode_steps", m.m_ep_steps.get()},  {"worker_network_share", m.m_worker_net_share.get()}};
  for (Mean* x : {&m.m_slam_total, &m.m_slam_obstacle, &m.m_slam_explored, &m.m_slam_pose, &m.m_local_loss,
                  &m.m_local_acc, &m.m_ppo_value, &m.m_ppo_action, &m.m_ppo_entropy, &m.m_ppo_return, &m.m_cov,
                  &m.m_cov_ratio, &m.m_pose_err, &m.m_odom_err, &m.m_ep_steps, &m.m_worker_net_share})
    *x = Mean{};
  const std::size_t fixed = out.size();
  m.evaluate_heldout(out);
  if (out.size() == fixed) {
    for (const char* k : {"heldout_slam_loss", "heldout_pose_loss", "heldout_pose_loss_odometry", "obstacle_truth_share",
                          "obstacle_pred_share", "explored_truth_share", "obstacle_iou", "obstacle_f1", "explored_iou",
                          "explored_f1"})
      out.emplace_back(k, std::nan(""));
  }
  return out;
}

}  // namespace ans::trainer
