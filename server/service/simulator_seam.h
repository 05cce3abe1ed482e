#pragma once
// The narrow seam between the DDS service and the simulator (server/sim, issue 3). The service validates every
// request first, so implementations get only known, owned environments and actions in the set. Nothing here
// implements it: until the simulator is connected the service answers step requests with ERROR_NOT_SERVING.
#include <cstdint>
#include <span>
#include <string>

#include "server/service/env_pool.h"

namespace ans::msg {
class ObservationBatch;  // idl/step.idl; include "idl/step.h" to fill it
}

namespace ans::service {

class SimulatorSeam {
 public:
  virtual ~SimulatorSeam() = default;
  // Starts episode `episode_id` of `scene` on `env`; its next observation has reset = true.
  virtual void reset(EnvId env, const std::string& scene, std::uint64_t episode_id) = 0;
  // Renders the current state of env_ids without stepping (the first observation after a reset), appending one
  // EnvObservation per env to out.envs().
  virtual void observe(std::span<const EnvId> env_ids, bool want_supervision, msg::ObservationBatch& out) = 0;
  // Steps env_ids[i] with actions[i], renders them in one batch and appends one EnvObservation per env to
  // out.envs() in the same order (worker / request ids are already set). Called from the service thread only.
  virtual void step(std::span<const EnvId> env_ids, std::span<const std::uint8_t> actions, bool want_supervision,
                    msg::ObservationBatch& out) = 0;

  // One request's share of a coalesced step (see step_coalesced).
  struct StepSlice {
    std::span<const EnvId> env_ids;
    std::span<const std::uint8_t> actions;
    bool want_supervision = false;
    msg::ObservationBatch* out = nullptr;  // this request's batch (ids set, envs empty)
  };
  // Steps the envs of several requests (disjoint sets) in ONE batched simulator step and render, appending each
  // slice's observations to its own batch as step() would. Each env's result must equal what step() gives it
  // alone (per-env state and RNG streams). Throws ans::Error only before anything is stepped. Returns false,
  // having done nothing, when the implementation does not batch across requests (this default): the service then
  // calls step() once per request.
  virtual bool step_coalesced(std::span<const StepSlice> slices) {
    (void)slices;
    return false;
  }
};

}  // namespace ans::service
