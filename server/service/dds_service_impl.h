#pragma once
// DdsService's private state and the service thread's methods, defined in three files by concept:
// dds_service.cpp (life cycle, peers, status), dds_service_control.cpp (joins, goodbyes, drain) and
// dds_service_steps.cpp (resets, step rounds, observation batches). Included only by those files.
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "dds/endpoint.h"
#include "dds/participant.h"
#include "idl/controlPubSubTypes.h"
#include "idl/stepPubSubTypes.h"
#include "server/service/dds_service.h"

namespace ans::service {

struct DdsService::Impl {
  using Clock = std::chrono::steady_clock;

  struct PeerNote {
    std::string peer;
    dds::PeerEvent event;
  };
  // A step request taken from the reader, with who sent it and its timestamps.
  struct Inbound {
    msg::StepRequest request;
    std::string sender;
    dds::SampleTimes times;
    double taken_s = 0.0;
  };
  struct PendingJoin {
    std::string worker;
    std::uint64_t request_id = 0;
    std::uint32_t count = 0;
    std::uint32_t min_count = 0;  // fewer is refused (EpisodeControl.min_count)
    std::size_t promised = 0;     // free envs held for it until it is granted (not free for other joins)
    Clock::time_point deadline;
    bool primed = false;  // the observation writer's priming sample is out
    Clock::time_point primed_at{};
  };
  static constexpr std::chrono::milliseconds kJoinMatchWait{2000};
  static constexpr std::chrono::milliseconds kPrimeWait{500};

  Impl(ServiceConfig c, SimulatorSeam* s);

  // dds_service.cpp
  void run();
  void handle_peer_notes();
  void reject(const std::string& worker, std::uint64_t request_id, const Rejection& r);
  // A deployment of several servers shares the topics: what is addressed to another server is not ours to answer
  // (not even with an error: the worker may be that server's). "" = any server.
  bool addressed_here(const std::string& addressee);
  void publish_status();
  void refresh_stats();

  // dds_service_control.cpp
  void handle_control();
  // The free envs promised to pending joins (not free for new ones, nor in the status).
  std::size_t reserved_by_pending() const;
  bool answers_reach(const std::string& worker) const;
  // A pending join is answered in two steps once the newcomer's readers are matched: the observation writer's
  // priming sample (prime()), then, when the worker's reader has acknowledged it (or after kPrimeWait), the ASSIGN.
  void handle_pending_joins();
  bool primed_acknowledged(const std::string& worker);
  void join(const PendingJoin& j);
  // A reader of another DDS vendor may not take a new writer's first samples: Cyclone DDS 0.10 starts a VOLATILE
  // reader at the first heartbeat it gets from a writer it knows, and everything up to that heartbeat's last
  // sequence number is history it skips. The server's side matches first, so the worker's reader often dropped the
  // first batch's DATA (writer not known yet) and then took the heartbeat sent with it as that start: the first
  // reset's answer never arrived (issue 15, 10 of 10 runs). So the writer's first sample is this empty batch
  // (request_id 0, which answers nothing), and the ASSIGN waits until the worker's reader has acknowledged it:
  // from then on the reader is in step with the writer and every answer is new to it.
  void prime(const std::string& worker);
  void send_assignment(const std::string& worker, std::uint64_t request_id, const std::vector<EnvId>& envs);
  // An EpisodeControl from this server to one worker on the assignment topic (ASSIGN, or a RELEASE of its envs).
  bool send_to_worker(const std::string& worker, std::uint64_t request_id, msg::ControlKind kind,
                      const std::vector<EnvId>& envs);
  // drain(): every joined worker is told its environments are taken back; pending joins are refused.
  void start_draining();

  // dds_service_steps.cpp
  void handle_reset();
  // Everything the reader holds now, in arrival order (never waits for more: a lone worker's latency stays).
  void take_requests();
  // ServiceConfig::coalesce_window: takes more requests until every joined worker has one queued or time is up.
  void wait_for_other_workers(std::uint64_t& seen);
  bool in_round(const std::string& worker) const;
  // Validates each queued request on its own (a rejection answers only that request) and steps the accepted ones
  // in rounds: a round holds at most one request per worker (its next one waits for the next round, so each
  // worker's requests keep their order) and at most max_envs_per_round environments.
  void serve_requests();
  bool admit(const Inbound& in);
  // Steps the round's requests in one simulator step when the seam can (else one step per request), then
  // publishes each worker's batch on its own topic.
  void step_round();
  void step_alone(const Inbound& in, msg::ObservationBatch& b);
  void count_stepped(const Inbound& in, double step_us);
  // Serially on the service thread. Writing a round's batches in parallel (one TBB task per worker's writer) was
  // measured: more CPU per env step (pool wake-ups and spinning) and no throughput on 2 cores (docs/DDS.md).
  void publish(const Inbound& in, msg::ObservationBatch& b, double step_us);
  void begin_batch(std::uint64_t rid, std::uint64_t seq);
  // Sends the batch; returns how long write() took (us).
  double finish_batch(Clock::time_point t0);

  ServiceConfig config;
  SimulatorSeam* sim;
  EnvPool pool;
  SessionManager sessions;
  dds::Participant participant;
  dds::Wakeup wakeup;
  std::mutex notes_mutex;
  std::deque<PeerNote> notes;
  dds::PeerCallback on_peer;
  dds::Reader<msg::StepRequestPubSubType> requests;
  dds::Reader<msg::EpisodeControlPubSubType> controls;
  dds::Writer<msg::EpisodeControlPubSubType> assignments;
  dds::Writer<msg::ErrorReplyPubSubType> errors;
  dds::Writer<msg::ServerStatusPubSubType> status;

  // Service-thread state. One observation writer per joined worker, on its own topic (dds/topics.h).
  using ObservationWriter = dds::Writer<msg::ObservationBatchPubSubType>;
  // The config asked for data-sharing (before server_dds_config turned it off for the UDP-only participant).
  const bool observation_data_sharing = config.observation_data_sharing && config.dds.transport.data_sharing;
  std::map<std::string, std::unique_ptr<ObservationWriter>> observations;
  std::string sender;  // of the control being handled
  StageTotals stages;
  // Step requests taken at this wake-up (slots reused) and the current round (indices into inbox).
  std::vector<Inbound> inbox;
  std::size_t inbox_size = 0;
  std::vector<std::size_t> round;
  std::size_t round_envs = 0;
  std::vector<std::unique_ptr<msg::ObservationBatch>> round_batches;
  std::vector<SimulatorSeam::StepSlice> slices;
  std::uint64_t step_rounds = 0;
  std::uint64_t coalesced_rounds = 0;
  std::uint64_t coalesced_requests = 0;
  std::vector<PendingJoin> pending_joins;
  struct JoinAnswer {
    std::uint64_t request_id = 0;
    std::vector<EnvId> envs;
  };
  std::map<std::string, JoinAnswer> joined;  // each worker's last granted JOIN, answered again on a repeat
  msg::EpisodeControl control_in;
  std::unique_ptr<msg::ObservationBatch> batch = std::make_unique<msg::ObservationBatch>();
  std::uint64_t steps = 0;
  std::uint64_t rejections = 0;
  std::uint64_t addressed_elsewhere = 0;
  bool draining = false;  // service thread
  std::atomic<bool> drain_requested{false};
  std::mutex drain_mutex;
  std::condition_variable drain_cv;
  bool drained = false;
  std::uint64_t busy_us = 0;
  Clock::time_point last_status = Clock::now();
  std::size_t last_status_free = SIZE_MAX;
  static constexpr std::chrono::milliseconds kStatusMinGap{50};

  mutable std::mutex stats_mutex;
  ServiceStats stats;
  std::atomic<bool> stopping{false};
  std::thread thread;
};

}  // namespace ans::service
