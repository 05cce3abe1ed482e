#pragma once
// The worker side of the ans DDS protocol (used by `ans agent`, `ans eval`, the trainer and tests): join, reset,
// step, release, goodbye. Blocking calls with timeouts; one thread at a time. pimpl keeps DDS headers out.
#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "dds/config.h"
#include "server/service/env_pool.h"
#include "server/service/rejection.h"

namespace ans::msg {
class ObservationBatch;
class StepRequest;
}  // namespace ans::msg

namespace ans::service {

// The latest ServerStatus, as a worker sees it.
struct ServerInfo {
  std::string name;
  std::size_t envs_total = 0, envs_free = 0, envs_assigned = 0, workers = 0;
  std::vector<std::string> scenes;
  float load = 0.0f;
  std::uint64_t steps_total = 0;
};

// Where the time of the last step() / send_step() / reset() went: seconds of the system clock, which the server's
// stage times (ServiceStats::stages) and SampleInfo timestamps share on one host.
struct StepTiming {
  double request_write_s = 0.0;    // before the request's write()
  double request_sent_s = 0.0;     // write() returned (serialized, handed to the transport)
  double batch_source_s = 0.0;     // the server wrote the answer
  double batch_received_s = 0.0;   // the answer reached this worker's reader
  double batch_taken_s = 0.0;      // taken (deserialized) by this worker
};

class WorkerClient {
 public:
  explicit WorkerClient(const dds::DdsConfig& config);  // throws ans::Error
  ~WorkerClient();                                      // says goodbye when joined
  WorkerClient(const WorkerClient&) = delete;
  WorkerClient& operator=(const WorkerClient&) = delete;

  const WorkerId& id() const;  // participant GUID prefix, what the server sees
  // Waits until a server's readers and writers have matched ours. false on timeout.
  bool wait_for_server(std::chrono::milliseconds timeout);

  // Asks for `count` environments; throws ans::Error with the server's reason (or a timeout) when refused.
  std::vector<EnvId> join(std::size_t count, std::chrono::milliseconds timeout);
  // join() with a given request id: a repeat of the same id is answered with the same environments (the server
  // keeps each worker's last granted join), which is what lets join() send its request again safely.
  std::vector<EnvId> send_join(std::uint64_t request_id, std::size_t count, std::chrono::milliseconds timeout);
  // Starts an episode on `envs` and waits for their first observations. Returns the rejection, if any.
  std::optional<Rejection> reset(std::span<const EnvId> envs, const std::string& scene, std::uint64_t episode_id,
                                 msg::ObservationBatch& out, std::chrono::milliseconds timeout);
  // One well-formed step of `envs` with `actions`; waits for the observation batch or the rejection.
  // want_supervision: also the ground-truth projection and true pose change (trainer rollouts).
  std::optional<Rejection> step(std::span<const EnvId> envs, std::span<const std::uint8_t> actions,
                                msg::ObservationBatch& out, std::chrono::milliseconds timeout,
                                bool want_supervision = false);
  // Sends `request` as given (request_id / seq / worker untouched) and waits for its answer. For tests of the
  // server's validation and for callers that build requests themselves.
  std::optional<Rejection> send_step(const msg::StepRequest& request, msg::ObservationBatch& out,
                                     std::chrono::milliseconds timeout);
  // The server's latest status (TRANSIENT_LOCAL: a newcomer gets the last one); nullopt when none arrives in time.
  std::optional<ServerInfo> status(std::chrono::milliseconds timeout);
  void release(std::span<const EnvId> envs);
  void goodbye();

  std::uint64_t next_request_id() { return ++last_request_id_; }
  const StepTiming& last_step_timing() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::uint64_t last_request_id_ = 0;
  std::uint64_t last_seq_ = 0;
  bool joined_ = false;
};

}  // namespace ans::service
