#pragma once
// Environments on a DDS server as run_episodes() sees them (policies/agent_stack.h): a WorkerClient's assigned
// environments, reset to the episodes a source names, stepped in one StepRequest per round, their observations
// decoded from the wire form (observation_codec.h). Used by `ans agent` (endless training-style episodes) and
// `ans eval` (named episodes of a split).
//
// Stop: the wire action set has no Stop (idl/step.idl), so a Stop ends the episode here: its last observation is
// the previous one with one more step, no motion, done. That is exactly what the simulator reports for a Stop
// (the view and coverage do not change), so runs match the in-process ones.
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "agent/policies/agent_stack.h"
#include "server/service/worker_client.h"

namespace ans::msg {
class ObservationBatch;
}

namespace ans::worker {

struct DdsEpisode {
  std::string scene;                 // pool scene id ("" = keep the env's scene)
  std::uint64_t episode_id = 0;      // index of the scene's named episode (service/episode_catalog.h)
  policies::EpisodeStart start;      // id, scene, explorable area, goal, seed; T_world_map is filled from the
                                     // first observation (the server's, snapped, start pose)
};

struct DdsEnvsConfig {
  int max_steps = 1000;  // episodes end here even when the server's episodes are longer
  std::chrono::milliseconds timeout{10000};  // per request
  bool want_supervision = false;  // steps ask for the ground-truth projection + true pose change (training)
  // When the server is lost (service::ServerLost), the episodes in progress end as lost (AgentObservation::lost)
  // and the client rejoins (WorkerClient::rejoin: the same server when it is back, else another) instead of
  // throwing. `stop` (optional) ends the search for a server.
  bool failover = false;
  std::function<bool()> stop;
  void validate() const;
};

class DdsEnvs final : public policies::EnvBackend {
 public:
  // `envs`: environments the client was assigned (WorkerClient::join). `episodes(i)` names episode i of
  // `num_episodes` (SIZE_MAX: endless). Throws ans::Error when the server rejects a request or does not answer.
  DdsEnvs(service::WorkerClient& client, std::vector<service::EnvId> envs,
          std::function<DdsEpisode(std::size_t)> episodes, std::size_t num_episodes, const DdsEnvsConfig& config);
  ~DdsEnvs() override;

  std::size_t size() const override { return envs_.size(); }
  std::size_t num_episodes() const override { return num_episodes_; }
  policies::EpisodeStart start(std::size_t env, std::size_t index) override;
  void step(std::span<const std::size_t> envs, std::span<const motion::Action> actions) override;
  policies::AgentObservation observation(std::size_t env) const override;

  service::EnvId env_id(std::size_t env) const { return envs_.at(env); }
  std::uint64_t steps() const { return steps_; }  // env steps taken through the server
  std::size_t failovers() const { return failovers_; }          // servers lost and replaced
  std::size_t lost_episodes() const { return lost_episodes_; }  // episodes cut off by them
  // Round trip of the last step request (send -> observation batch), microseconds.
  double last_round_trip_us() const { return last_rtt_us_; }
  const std::vector<std::uint8_t>& rgb(std::size_t env) const { return slots_.at(env).rgb; }

 private:
  struct Slot {
    std::vector<float> depth_m;
    std::vector<std::uint8_t> rgb;
    std::vector<std::uint8_t> proj_bits;  // valid when has_supervision
    bool has_supervision = false;
    Pose2 true_change;
    Pose2 odometry, T_world_agent;
    int step = 0;
    bool collided = false, done = true, lost = false;  // idle (done) until started
    double covered_m2 = 0.0, coverage_ratio = 0.0;
  };
  void decode(std::size_t env, const void* observation);  // msg::EnvObservation
  std::size_t slot_of(service::EnvId id) const;
  // The server is lost: the episodes in progress end as lost, and the envs are replaced by a rejoin's (none when
  // the stop predicate says so first: the caller's loop stops).
  void fail_over(const std::string& why);
  static void mark_lost(Slot& s);  // done, lost, no motion, no supervision

  service::WorkerClient& client_;
  std::vector<service::EnvId> envs_;
  std::function<DdsEpisode(std::size_t)> episodes_;
  std::size_t num_episodes_;
  DdsEnvsConfig config_;
  std::vector<Slot> slots_;
  std::unique_ptr<msg::ObservationBatch> batch_;
  std::vector<service::EnvId> step_ids_;
  std::vector<std::uint8_t> step_actions_;
  std::vector<std::size_t> step_slots_;
  std::uint64_t steps_ = 0;
  double last_rtt_us_ = 0.0;
  std::size_t failovers_ = 0, lost_episodes_ = 0;
};

}  // namespace ans::worker
