#include "agent/worker/dds_envs.h"

#include <algorithm>
#include <cstring>

#include "common/error.h"
#include "common/log.h"
#include "idl/step.h"
#include "server/service/observation_codec.h"

namespace ans::worker {

void DdsEnvsConfig::validate() const {
  require(max_steps >= 1, "dds envs: max_steps must be >= 1");
  require(timeout.count() > 0, "dds envs: the request timeout must be positive");
}

DdsEnvs::DdsEnvs(service::WorkerClient& client, std::vector<service::EnvId> envs,
                 std::function<DdsEpisode(std::size_t)> episodes, std::size_t num_episodes,
                 const DdsEnvsConfig& config)
    : client_(client),
      envs_(std::move(envs)),
      episodes_(std::move(episodes)),
      num_episodes_(num_episodes),
      config_(config),
      batch_(std::make_unique<msg::ObservationBatch>()) {
  config_.validate();
  require(!envs_.empty(), "dds envs: no environments assigned");
  require(envs_.size() <= msg::kMaxEnvsPerBatch, "dds envs: " + std::to_string(envs_.size()) +
                                                     " environments, one batch carries at most " +
                                                     std::to_string(msg::kMaxEnvsPerBatch));
  slots_.resize(envs_.size());
  for (Slot& s : slots_) {
    s.depth_m.resize(msg::kDepthPixels);
    s.rgb.resize(msg::kRgbBytes);
    s.proj_bits.resize(msg::kProjBytes);
  }
  step_ids_.reserve(envs_.size());
  step_actions_.reserve(envs_.size());
  step_slots_.reserve(envs_.size());
}

DdsEnvs::~DdsEnvs() = default;

std::size_t DdsEnvs::slot_of(service::EnvId id) const {
  for (std::size_t k = 0; k < envs_.size(); ++k)
    if (envs_[k] == id) return k;
  throw Error("dds envs: the server answered for environment " + std::to_string(id) + ", which is not ours");
}

void DdsEnvs::decode(std::size_t env, const void* p) {
  const auto& o = *static_cast<const msg::EnvObservation*>(p);
  Slot& s = slots_[env];
  service::codec::decode_depth(o.depth_mm(), s.depth_m);
  std::memcpy(s.rgb.data(), o.rgb().data(), s.rgb.size());
  s.odometry = service::codec::from_wire(o.odom_dx_m(), o.odom_dy_m(), o.odom_dtheta_rad());
  s.has_supervision = o.has_supervision();
  if (s.has_supervision) {
    std::memcpy(s.proj_bits.data(), o.proj_bits().data(), s.proj_bits.size());
    s.true_change = service::codec::from_wire(o.true_dx_m(), o.true_dy_m(), o.true_dtheta_rad());
  }
  s.T_world_agent = Pose2{o.world_x_m(), o.world_y_m(), o.world_theta_rad()};
  s.step = static_cast<int>(o.step());
  s.lost = false;
  s.collided = o.collided();
  s.done = o.done() || s.step >= config_.max_steps;
  s.covered_m2 = o.covered_m2();
  s.coverage_ratio = o.coverage_ratio();
}

void DdsEnvs::mark_lost(Slot& s) {
  s.done = s.lost = true;
  s.odometry = s.true_change = Pose2{};
  s.has_supervision = s.collided = false;
}

void DdsEnvs::fail_over(const std::string& why) {
  std::size_t lost = 0;
  for (Slot& s : slots_) {
    if (s.done) continue;  // finished (a result) or idle: not lost
    mark_lost(s);
    ++lost;
  }
  const std::string from = client_.server();
  lost_episodes_ += lost;
  if (config_.stop && config_.stop()) {  // shutting down anyway (e.g. SIGINT to all, the server drained first)
    log::info("worker", client_.id(), ": ", why, "; stopping, not rejoining");
    return;
  }
  log::warn("worker", client_.id(), ": ", why, "; ", lost, " episode", lost == 1 ? "" : "s",
            " in progress lost, rejoining");
  try {
    envs_ = client_.rejoin(envs_.size(), config_.stop);
  } catch (const Error& e) {
    if (!(config_.stop && config_.stop())) throw;
    log::info("worker", client_.id(), ": stopped while rejoining");
    return;
  }
  require(envs_.size() == slots_.size(), "dds envs: the rejoin gave " + std::to_string(envs_.size()) + " envs for " +
                                             std::to_string(slots_.size()));
  ++failovers_;
  log::info("worker", client_.id(), ": moved from ", from, " to ", client_.server(), " after ", failovers_,
            " failover", failovers_ == 1 ? "" : "s", ", ", lost_episodes_, " episodes lost so far");
}

policies::EpisodeStart DdsEnvs::start(std::size_t env, std::size_t index) {
  DdsEpisode e = episodes_(index);
  for (;;) {
    if (config_.stop && config_.stop()) {  // shutting down (also after a failover that did not rejoin for it):
      mark_lost(slots_[env]);               // the episode never starts, the loop stops after this round
      return e.start;
    }
    const service::EnvId id = envs_.at(env);
    try {
      if (auto rej = client_.reset(std::span<const service::EnvId>(&id, 1), e.scene, e.episode_id, *batch_,
                                   config_.timeout)) {
        throw Error("dds envs: reset of environment " + std::to_string(id) + " to " + e.scene + ":" +
                    std::to_string(e.episode_id) + " refused: " + rej->reason);
      }
      break;
    } catch (const service::ServerLost& lost) {
      if (!config_.failover) throw;
      fail_over(lost.what());
    }
  }
  const service::EnvId id = envs_.at(env);
  require(batch_->envs().size() == 1 && batch_->envs()[0].env_id() == id,
          "dds envs: the reset of environment " + std::to_string(id) + " was answered for other environments");
  decode(env, &batch_->envs()[0]);
  e.start.T_world_map = slots_[env].T_world_agent;
  return e.start;
}

void DdsEnvs::step(std::span<const std::size_t> envs, std::span<const motion::Action> actions) {
  step_ids_.clear();
  step_actions_.clear();
  step_slots_.clear();
  for (std::size_t k = 0; k < envs.size(); ++k) {
    Slot& s = slots_.at(envs[k]);
    if (s.done) continue;  // as the simulator: a done env ignores its action
    if (actions[k] == motion::Action::Stop) {
      s.odometry = Pose2{};
      s.true_change = Pose2{};
      s.collided = false;
      ++s.step;
      s.done = true;
      continue;
    }
    step_ids_.push_back(envs_[envs[k]]);
    step_actions_.push_back(static_cast<std::uint8_t>(actions[k]));
    step_slots_.push_back(envs[k]);
  }
  if (step_ids_.empty()) return;
  // batch_ is not cleared: taking a batch resizes envs() to what arrived and overwrites every field, and a
  // vector that already has that size constructs (zero-fills, ~83 KB each) nothing.
  const auto t0 = std::chrono::steady_clock::now();
  try {
    if (auto rej = client_.step(step_ids_, step_actions_, *batch_, config_.timeout, config_.want_supervision)) {
      throw Error("dds envs: step refused: " + rej->reason);
    }
  } catch (const service::ServerLost& lost) {
    if (!config_.failover) throw;
    return fail_over(lost.what());
  }
  last_rtt_us_ = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
  require(batch_->envs().size() == step_ids_.size(),
          "dds envs: " + std::to_string(batch_->envs().size()) + " observations for " +
              std::to_string(step_ids_.size()) + " stepped environments");
  for (const msg::EnvObservation& o : batch_->envs()) decode(slot_of(o.env_id()), &o);
  steps_ += step_ids_.size();
}

policies::AgentObservation DdsEnvs::observation(std::size_t env) const {
  const Slot& s = slots_[env];
  policies::AgentObservation o;
  o.depth_m = s.depth_m;
  o.rgb = s.rgb;
  o.width = o.height = static_cast<int>(msg::kImageSide);
  o.odometry = s.odometry;
  o.has_supervision = s.has_supervision;
  if (s.has_supervision) {
    o.proj_bits = s.proj_bits;
    o.true_change = s.true_change;
  }
  o.step = s.step;
  o.collided = s.collided;
  o.done = s.done;
  o.lost = s.lost;
  o.covered_m2 = s.covered_m2;
  o.coverage_ratio = s.coverage_ratio;
  o.T_world_agent = s.T_world_agent;
  return o;
}

}  // namespace ans::worker
