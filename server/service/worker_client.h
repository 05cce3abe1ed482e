#pragma once
// The worker side of the ans DDS protocol (used by `ans agent`, `ans eval`, the trainer and tests): choose a server,
// join, reset, step, release, goodbye, and rejoin after the server is lost. Blocking calls with timeouts; one thread
// at a time. pimpl keeps DDS headers out.
//
// Several servers may share a domain: every request names its server (its --name), and a server ignores what is
// addressed to another. join() picks the server (ServerChoice: a name, or the one with the most free environments
// that serves the scenes asked for); the worker's envs always come from that one server.
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "common/error.h"
#include "dds/config.h"
#include "server/service/env_pool.h"
#include "server/service/rejection.h"

namespace ans::msg {
class ObservationBatch;
class StepRequest;
}  // namespace ans::msg

namespace ans::service {

// The latest ServerStatus of one server, as a worker sees it.
struct ServerInfo {
  std::string name;
  std::string participant;  // the server's participant (GUID prefix): how its departure is noticed
  std::size_t envs_total = 0, envs_free = 0, envs_assigned = 0, workers = 0;
  std::vector<std::string> scenes;
  float load = 0.0f;
  std::uint64_t steps_total = 0;
  bool draining = false;  // shutting down: refuses joins
  double camera_height_m = 0.0, camera_hfov_deg = 0.0;  // its camera (0: a server that does not say)
};

// Which server join() may choose.
struct ServerChoice {
  std::string name;                 // only this server (`--server NAME`); "" = any
  std::vector<std::string> scenes;  // it must serve all of these (an eval split's scenes); empty = any scenes
  bool suits(const ServerInfo& s) const;
};

// The server this client had joined is gone: its participant left the domain (killed, host down), it took the
// environments back (a planned shutdown: ServerStatus draining), it no longer knows this worker (restarted), or it
// did not answer a request in time. Whatever was in flight there is lost; rejoin() finds envs again.
struct ServerLost : Error {
  using Error::Error;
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

  void set_choice(ServerChoice choice) { choice_ = std::move(choice); }
  // The servers whose status has arrived and whose participant is still in the domain.
  std::vector<ServerInfo> servers();
  // Asks for `count` environments from one server: the joined one when already joined (a second join adds envs),
  // else the choice's best (most free envs; the next one when refused). A server short of envs gives fewer, down
  // to `min_count` (0: any number from 1). Waits up to `timeout` for a server's status. Throws ans::Error naming
  // each server's reason and free envs (or the timeout) when none gives them. A server that did not answer in time
  // is told to forget the join (a GOODBYE), and a grant that still comes from it is given back.
  std::vector<EnvId> join(std::size_t count, std::chrono::milliseconds timeout, std::size_t min_count = 0);
  // join() with a given request id, to the joined (or else the chosen) server: a repeat of the same id is answered
  // with the same environments (the server keeps each worker's last granted join), which is what lets join() send
  // its request again safely.
  std::vector<EnvId> send_join(std::uint64_t request_id, std::size_t count, std::chrono::milliseconds timeout,
                               std::size_t min_count = 0);
  // Waits for a place: all `count` envs from one server (all or nothing), asking the servers whose status shows
  // room (`previous` first when it is one of them, else the most free), again each time a status shows room (or
  // after 0.25 s doubling to 2 s). When none has room it says so once (a warning naming each server's free envs)
  // and keeps trying until `stop()` says so (then ans::Error). Not joined before.
  std::vector<EnvId> place(std::size_t count, const std::function<bool()>& stop, const std::string& previous = "");
  // After ServerLost: leaves the old session (a goodbye, in case that server still lives) and place()s `count`
  // envs again: the same server when it is back with room (a new participant under the same name), else the best
  // other one. Throws ans::Error when `stop()` says so.
  std::vector<EnvId> rejoin(std::size_t count, const std::function<bool()>& stop);
  // The server joined ("" before the first join).
  const std::string& server() const { return server_; }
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
  // The latest status of the joined server (before a join: of the server join() would choose); TRANSIENT_LOCAL, so
  // a newcomer gets each server's last one. nullopt when none arrives in time.
  std::optional<ServerInfo> status(std::chrono::milliseconds timeout);
  void release(std::span<const EnvId> envs);
  void goodbye();

  std::uint64_t next_request_id() { return ++last_request_id_; }
  const StepTiming& last_step_timing() const;

 private:
  // One join request (one id) to each candidate in turn until one grants it; a refusal or silence is added to
  // `reasons`. Each server's answer is waited for until `deadline`, and at least `at_least`.
  std::optional<std::vector<EnvId>> ask_servers(const std::vector<ServerInfo>& candidates, std::size_t count,
                                                std::size_t min_count, std::uint64_t request_id,
                                                std::chrono::steady_clock::time_point deadline,
                                                std::chrono::milliseconds at_least, std::string& reasons);

  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::uint64_t last_request_id_ = 0;
  std::uint64_t last_seq_ = 0;
  bool joined_ = false;
  ServerChoice choice_;
  std::string server_;  // joined, or being joined
};

}  // namespace ans::service
