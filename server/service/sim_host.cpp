#include "server/service/sim_host.h"

#include <algorithm>
#include <cstring>

#include "common/error.h"
#include "idl/step.h"
#include "server/service/observation_codec.h"

namespace ans::service {

SimHost::SimHost(const sim::SimConfig& config, const motion::MotionModel& model, const EpisodeCatalog& catalog,
                 std::size_t num_envs)
    : catalog_(catalog) {
  require(num_envs >= 1, "sim host: need at least one environment");
  require(config.camera.width == static_cast<int>(msg::kImageSide) &&
              config.camera.height == static_cast<int>(msg::kImageSide),
          "sim host: the camera must be " + std::to_string(msg::kImageSide) + " x " +
              std::to_string(msg::kImageSide) + " (the ObservationBatch frame size)");
  require(config.ground_truth, "sim host: observations carry coverage, so ground_truth must be on");
  sim_ = std::make_unique<sim::Simulator>(config, model, num_envs);
  require(2 * config.projection.vision_range * config.projection.vision_range <= 8 * static_cast<int>(msg::kProjBytes),
          "sim host: a vision range of " + std::to_string(config.projection.vision_range) +
              " cells does not fit the observation's egocentric projection");
  episode_ids_.assign(num_envs, 0);
  envs_.reserve(num_envs);
  actions_.reserve(num_envs);
  targets_.reserve(num_envs);
  first_entry_.reserve(num_envs);
  fill_ = [this](std::size_t k) {
    const Target& t = targets_[k];
    fill_observation(*sim_, envs_[k], episode_ids_[envs_[k]], t.want_supervision, *t.obs);
  };
  const std::vector<std::string> ids = catalog_.scene_ids();
  scene_ids_.resize(num_envs);
  for (std::size_t i = 0; i < num_envs; ++i) reset(static_cast<EnvId>(i), ids[i % ids.size()], 0);
}

SimHost::~SimHost() = default;

void SimHost::reset(EnvId env, const std::string& scene, std::uint64_t episode_id) {
  require(env < sim_->size(), "sim host: environment " + std::to_string(env) + " out of range");
  const std::string id = scene.empty() ? scene_ids_[env] : scene;  // "" keeps the current scene
  sim_->reset(env, catalog_.episode(id, episode_id).spec);
  scene_ids_[env] = id;
  episode_ids_[env] = episode_id;
}

void SimHost::observe(std::span<const EnvId> env_ids, bool want_supervision, msg::ObservationBatch& out) {
  for (EnvId env : env_ids) {
    require(env < sim_->size(), "sim host: environment " + std::to_string(env) + " out of range");
    append(env, want_supervision, out);
  }
}

void SimHost::step(std::span<const EnvId> env_ids, std::span<const std::uint8_t> actions, bool want_supervision,
                   msg::ObservationBatch& out) {
  const StepSlice slice{env_ids, actions, want_supervision, &out};
  step_into({&slice, 1});
}

bool SimHost::step_coalesced(std::span<const StepSlice> slices) {
  step_into(slices);
  return true;
}

void SimHost::step_into(std::span<const StepSlice> slices) {
  envs_.clear();
  actions_.clear();
  for (const StepSlice& s : slices) {
    require(s.env_ids.size() == s.actions.size() && s.out != nullptr, "sim host: malformed coalesced slice");
    envs_.insert(envs_.end(), s.env_ids.begin(), s.env_ids.end());
    for (std::uint8_t a : s.actions) actions_.push_back(static_cast<motion::Action>(a));
  }
  // Size every batch before taking pointers into any (slices may share one); each slice's entries start where the
  // batch ended when it was sized.
  first_entry_.clear();
  for (const StepSlice& s : slices) {
    first_entry_.push_back(s.out->envs().size());
    s.out->envs().resize(s.out->envs().size() + s.env_ids.size());
  }
  targets_.clear();
  for (std::size_t j = 0; j < slices.size(); ++j)
    for (std::size_t e = 0; e < slices[j].env_ids.size(); ++e)
      targets_.push_back({&slices[j].out->envs()[first_entry_[j] + e], slices[j].want_supervision});
  try {
    sim_->step(envs_, actions_, fill_);  // validates everything (duplicates across slices too) before stepping
  } catch (...) {
    for (std::size_t j = slices.size(); j-- > 0;) slices[j].out->envs().resize(first_entry_[j]);  // in reverse
    throw;
  }
}

void SimHost::append(EnvId env, bool want_supervision, msg::ObservationBatch& out) const {
  out.envs().emplace_back();
  fill_observation(*sim_, env, episode_ids_[env], want_supervision, out.envs().back());
}

void fill_observation(const sim::Simulator& sim, std::size_t i, std::uint64_t episode_id, bool want_supervision,
                      msg::EnvObservation& o) {
  const sim::EnvState& s = sim.state(i);
  const sim::StepResult& r = s.last;
  o.env_id(static_cast<std::uint32_t>(i));
  o.episode_id(episode_id);
  o.step(static_cast<std::uint32_t>(s.step));
  const std::span<const std::uint8_t> rgb = sim.frames().rgb(i);
  std::memcpy(o.rgb().data(), rgb.data(), std::min(rgb.size_bytes(), o.rgb().size()));
  codec::encode_depth(sim.frames().depth(i), o.depth_mm());
  const codec::WirePose odom = codec::to_wire(r.odometry);
  o.odom_dx_m(odom.x);
  o.odom_dy_m(odom.y);
  o.odom_dtheta_rad(odom.theta);
  o.collided(r.collided);
  o.done(r.done);
  o.reset(s.step == 0);
  o.has_supervision(want_supervision);
  if (want_supervision) {
    codec::pack_bits(sim.gt_projection(i), o.proj_bits());
    const codec::WirePose t = codec::to_wire(r.true_delta);
    o.true_dx_m(t.x);
    o.true_dy_m(t.y);
    o.true_dtheta_rad(t.theta);
  } else {
    o.true_dx_m(0.0f);
    o.true_dy_m(0.0f);
    o.true_dtheta_rad(0.0f);
  }
  o.covered_m2(r.covered_m2);
  o.coverage_ratio(r.coverage_ratio);
  o.world_x_m(s.T_world_agent.x);
  o.world_y_m(s.T_world_agent.y);
  o.world_theta_rad(s.T_world_agent.theta);
}

}  // namespace ans::service
