#pragma once
// The simulator behind the DDS service: K environments of one batched ans::sim::Simulator over a scene pool
// (EpisodeCatalog). A step request steps and renders only the sender's environments, in one batched call; the
// others are untouched, so workers run at their own pace. Fills ObservationBatch entries in the wire format
// (observation_codec.h). Called from the service thread only.
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "server/motion/action.h"
#include "server/motion/model.h"
#include "server/service/episode_catalog.h"
#include "server/service/simulator_seam.h"
#include "server/sim/simulator.h"

namespace ans::msg {
class EnvObservation;
}

namespace ans::service {

class SimHost final : public SimulatorSeam {
 public:
  // Every env starts on episode 0 of scene i % scenes (so a step before any reset is valid).
  SimHost(const sim::SimConfig& config, const motion::MotionModel& model, const EpisodeCatalog& catalog,
          std::size_t num_envs);
  ~SimHost() override;

  void reset(EnvId env, const std::string& scene, std::uint64_t episode_id) override;
  void observe(std::span<const EnvId> env_ids, bool want_supervision, msg::ObservationBatch& out) override;
  void step(std::span<const EnvId> env_ids, std::span<const std::uint8_t> actions, bool want_supervision,
            msg::ObservationBatch& out) override;
  // All slices' envs in one Simulator::step (one render batch); the Simulator steps a subset exactly as alone.
  bool step_coalesced(std::span<const StepSlice> slices) override;

  std::size_t size() const { return sim_->size(); }
  const sim::Simulator& simulator() const { return *sim_; }
  const EpisodeCatalog& catalog() const { return catalog_; }
  std::uint64_t episode_id(EnvId env) const { return episode_ids_.at(env); }

 private:
  // Appends env's observation to out on the calling thread (observe(): resets, first frames).
  void append(EnvId env, bool want_supervision, msg::ObservationBatch& out) const;
  // Steps envs_ / actions_ and fills targets_[k] for envs_[k] inside the simulator's ground-truth parallel region
  // (no extra TBB wake-up: a separate parallel fill cost more CPU than it saved, docs/DDS.md). Sizes the batches
  // first and restores them when the step throws (it throws before stepping anything).
  struct Target {
    msg::EnvObservation* obs = nullptr;
    bool want_supervision = false;
  };
  void step_into(std::span<const StepSlice> slices);

  const EpisodeCatalog& catalog_;
  std::unique_ptr<sim::Simulator> sim_;
  std::vector<std::string> scene_ids_;  // pool scene id of each env's episode
  std::vector<std::uint64_t> episode_ids_;
  std::vector<std::size_t> envs_;           // step() buffers, reserved for all envs
  std::vector<motion::Action> actions_;
  std::vector<Target> targets_;
  std::vector<std::size_t> first_entry_;  // per slice
  sim::Simulator::EnvDone fill_;  // fills targets_[k] from envs_[k]
};

// Fills one wire observation of env i from the simulator's current state (shared with tests and benchmarks).
void fill_observation(const sim::Simulator& sim, std::size_t i, std::uint64_t episode_id, bool want_supervision,
                      msg::EnvObservation& out);

}  // namespace ans::service
