#include "agent/policies/explorer.h"

#include <chrono>
#include <string>

#include "common/error.h"
#include "server/service/observation_codec.h"

namespace ans::policies {

void ExploreConfig::validate() const {
  sim.validate();
  mapper.validate();
  require(log_every >= 1, "explore: log_every must be >= 1");
  require(threads >= 0, "explore: threads must be >= 0");
}

// The simulator as run_episodes() sees it. Readings go through the wire's rounding (millimetre depth, float
// odometry) so the agent stack gets exactly what a DDS worker would get from a server stepping the same episode.
class Explorer::Backend final : public EnvBackend {
 public:
  Backend(sim::Simulator& sim, std::span<const sim::EpisodeSpec> episodes, bool supervision, double& sim_seconds)
      : sim_(sim), episodes_(episodes), supervision_(supervision), sim_seconds_(sim_seconds) {
    depth_.resize(sim.size());
    for (auto& d : depth_) d.resize(sim.frames().depth(0).size());
    if (supervision_) {
      proj_bits_.resize(sim.size());
      const size_t V = static_cast<size_t>(sim.config().projection.vision_range);
      for (auto& b : proj_bits_) b.resize((2 * V * V + 7) / 8);
    }
  }
  size_t size() const override { return sim_.size(); }
  size_t num_episodes() const override { return episodes_.size(); }

  EpisodeStart start(size_t env, size_t index) override {
    const sim::EpisodeSpec& spec = episodes_[index];
    sim_.reset(env, spec);
    round_trip(env);
    const sim::EnvState& s = sim_.state(env);
    EpisodeStart e;
    e.episode_id = spec.id;
    e.scene_id = spec.scene->id();
    e.explorable_m2 = s.region.area_m2;
    e.T_world_map = s.episode.T_world_start;  // as snapped by the simulator
    e.goal = spec.goal;
    e.seed = spec.seed;
    return e;
  }

  void step(std::span<const size_t> envs, std::span<const motion::Action> actions) override {
    const auto t0 = std::chrono::steady_clock::now();
    // Every env in order: the full batched step (no copies); else only those envs.
    bool all = envs.size() == sim_.size();
    for (size_t k = 0; all && k < envs.size(); ++k) all = envs[k] == k;
    if (all)
      sim_.step(actions);
    else
      sim_.step(envs, actions);
    for (size_t env : envs) round_trip(env);
    sim_seconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }

  AgentObservation observation(size_t env) const override {
    const sim::EnvState& s = sim_.state(env);
    AgentObservation o;
    o.depth_m = depth_[env];
    o.rgb = sim_.frames().rgb(env);
    o.width = sim_.frames().width();
    o.height = sim_.frames().height();
    o.odometry = service::codec::round_trip(s.last.odometry);
    if (supervision_) {
      o.has_supervision = true;
      o.proj_bits = proj_bits_[env];
      o.true_change = service::codec::round_trip(s.last.true_delta);
    }
    o.step = s.step;
    o.collided = s.last.collided;
    o.done = s.done;
    o.covered_m2 = s.last.covered_m2;
    o.coverage_ratio = s.last.coverage_ratio;
    o.T_world_agent = s.T_world_agent;
    return o;
  }

 private:
  void round_trip(size_t env) {
    service::codec::round_trip_depth(sim_.frames().depth(env), depth_[env]);
    if (supervision_) service::codec::pack_bits(sim_.gt_projection(env), proj_bits_[env]);
  }

  sim::Simulator& sim_;
  std::span<const sim::EpisodeSpec> episodes_;
  bool supervision_;
  double& sim_seconds_;
  std::vector<std::vector<float>> depth_;
  std::vector<std::vector<std::uint8_t>> proj_bits_;  // the wire's bit-packed ground truth
};

Explorer::Explorer(const ExploreConfig& config, const motion::MotionModel& model, Policy& policy,
                   Perception* perception)
    : config_(config) {
  config_.validate();
  require(policy.size() >= 1, "explore: the policy has no environments");
  AgentStackConfig stack;
  stack.mapper = config_.mapper;
  stack.set_camera(config_.sim.camera.width, config_.sim.camera.height, config_.sim.camera.hfov_deg,
                   config_.sim.camera.height_m);
  stack.log_every = config_.log_every;
  stack.max_steps = config_.sim.max_steps;
  stack.threads = config_.threads;
  stack_ = std::make_unique<AgentStack>(stack, policy, perception);
  sim_ = std::make_unique<sim::Simulator>(config_.sim, model, policy.size());
}

Explorer::~Explorer() = default;

std::vector<EpisodeRecord> Explorer::run(std::span<const sim::EpisodeSpec> episodes) {
  Backend backend(*sim_, episodes, config_.supervision, sim_seconds_);
  EpisodeHooks hooks;
  if (step_hook_) hooks.on_step = [this](size_t env) { step_hook_(*this, env); };
  if (end_hook_) hooks.on_episode_end = [this](size_t env, const EpisodeRecord& r) { end_hook_(*this, env, r); };
  return run_episodes(*stack_, backend, hooks);
}

}  // namespace ans::policies
