#include "server/service/dds_service.h"

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <deque>
#include <map>
#include <mutex>
#include <thread>

#include "common/error.h"
#include "common/log.h"
#include "dds/endpoint.h"
#include "dds/participant.h"
#include "dds/topics.h"
#include "idl/controlPubSubTypes.h"
#include "idl/stepPubSubTypes.h"
#include "server/service/request_validator.h"

namespace ans::service {
namespace {
using Clock = std::chrono::steady_clock;

static_assert(static_cast<int>(RejectCode::kNotServing) == static_cast<int>(msg::ERROR_NOT_SERVING));
static_assert(kNumActions == msg::kActionCount);

}  // namespace

void ServiceConfig::validate() const {
  require(!name.empty(), "service: the server name is empty");
  dds.validate();
  pool.validate();
  sessions.validate();
  require(sessions.max_envs_per_worker <= msg::kMaxEnvsPerBatch,
          "service: max_envs_per_worker " + std::to_string(sessions.max_envs_per_worker) + " exceeds the " +
              std::to_string(msg::kMaxEnvsPerBatch) + " environments one ObservationBatch can carry");
  require(status_period.count() > 0, "service: status period must be positive");
  // The status lists every scene (a worker picks from them, an eval client checks its split is served): none may
  // be cut off.
  require(pool.scenes.size() <= msg::kMaxStatusScenes,
          "service: " + std::to_string(pool.scenes.size()) + " scenes, a server serves at most " +
              std::to_string(msg::kMaxStatusScenes) + " (start several servers on parts of the dataset, "
              "--scenes-filter)");
  for (const std::string& id : pool.scenes)
    require(id.size() <= msg::kSceneIdChars, "service: scene id '" + id.substr(0, 40) + "...' is longer than " +
                                                 std::to_string(msg::kSceneIdChars) + " characters");
  require(coalesce_window.count() >= 0 && coalesce_window <= std::chrono::seconds(1),
          "service: coalesce window " + std::to_string(coalesce_window.count()) + " us is outside 0..1 s");
  require(max_envs_per_round >= sessions.max_envs_per_worker,
          "service: max_envs_per_round " + std::to_string(max_envs_per_round) +
              " is below max_envs_per_worker " + std::to_string(sessions.max_envs_per_worker) +
              " (one request must fit a round)");
}

namespace {

// See ServiceConfig::shm_to_workers. A UDP-less config (nothing else to fall back to) keeps what it asked for.
dds::DdsConfig server_dds_config(const ServiceConfig& config) {
  dds::DdsConfig c = config.dds;
  if (!config.shm_to_workers && c.transport.udp) {
    c.transport.shm = false;
    c.transport.data_sharing = false;
  }
  return c;
}

}  // namespace

struct DdsService::Impl {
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
    Clock::time_point deadline;
    bool primed = false;  // the observation writer's priming sample is out
    Clock::time_point primed_at{};
  };
  static constexpr std::chrono::milliseconds kJoinMatchWait{2000};
  static constexpr std::chrono::milliseconds kPrimeWait{500};

  Impl(ServiceConfig c, SimulatorSeam* s)
      : config(std::move(c)),
        sim(s),
        pool(config.pool),
        sessions(pool, config.sessions),
        participant(server_dds_config(config)),
        on_peer([this](const std::string& peer, dds::PeerEvent e) {
          if (e == dds::PeerEvent::kMatched) return;
          std::lock_guard lock(notes_mutex);
          notes.push_back({peer, e});
        }),
        requests(participant, dds::topics::kStepRequest, dds::profiles::kRequestReader, &wakeup, on_peer),
        controls(participant, dds::topics::kControl, dds::profiles::kControlReader, &wakeup, on_peer),
        assignments(participant, dds::topics::kAssignment, dds::profiles::kControlWriter, &wakeup),
        errors(participant, dds::topics::kError, dds::profiles::kErrorWriter, &wakeup),
        status(participant, dds::topics::kStatus, dds::profiles::kStatusWriter) {
    refresh_stats();
  }

  void run() {
    std::uint64_t seen = wakeup.count();
    Clock::time_point next_status = Clock::now();
    while (!stopping.load()) {
      // Acknowledgements of a priming sample wake nobody: poll for them while a join waits on one.
      seen = wakeup.wait_for(seen, std::chrono::milliseconds(pending_joins.empty() ? 50 : 2));
      handle_peer_notes();
      if (drain_requested.load() && !draining) start_draining();
      while (controls.take(control_in, &sender)) handle_control();
      handle_pending_joins();
      take_requests();
      if (inbox_size > 0 && config.coalesce_window.count() > 0) wait_for_other_workers(seen);
      serve_requests();
      // Periodically, and soon after the free envs changed, so workers choosing a server see the pool as it is.
      const std::size_t free_now = draining ? 0 : pool.num_free();
      if (Clock::now() >= next_status || (free_now != last_status_free && Clock::now() >= last_status + kStatusMinGap)) {
        publish_status();
        next_status = Clock::now() + config.status_period;
      }
      refresh_stats();
    }
  }

  void handle_peer_notes() {
    std::deque<PeerNote> batch;
    {
      std::lock_guard lock(notes_mutex);
      batch.swap(notes);
    }
    for (const PeerNote& n : batch) {
      std::erase_if(pending_joins, [&](const PendingJoin& j) { return j.worker == n.peer; });
      joined.erase(n.peer);
      sessions.leave(n.peer, n.event == dds::PeerEvent::kLivelinessLost ? LeaveReason::kLivelinessLost
                                                                          : LeaveReason::kUnmatched);
      observations.erase(n.peer);
    }
  }

  void reject(const std::string& worker, std::uint64_t request_id, const Rejection& r) {
    ++rejections;
    log::warn("service", "rejected (", to_string(r.code), "): ", r.reason);
    msg::ErrorReply e;
    e.worker(worker.substr(0, msg::kWorkerIdChars));
    e.request_id(request_id);
    e.code(static_cast<msg::ErrorCode>(r.code));
    e.reason(r.reason.substr(0, 255));
    e.server(config.name.substr(0, 64));
    refresh_stats();  // before the reply, so a client that saw the reply sees the count
    if (!errors.write(e)) log::warn("service", "could not send the error reply to ", worker);
  }

  // A deployment of several servers shares the topics: what is addressed to another server is not ours to answer
  // (not even with an error: the worker may be that server's). "" = any server.
  bool addressed_here(const std::string& addressee) {
    if (addressee.empty() || addressee == config.name) return true;
    ++addressed_elsewhere;
    return false;
  }

  void handle_control() {
    const msg::EpisodeControl& c = control_in;
    if (!addressed_here(c.server().to_string())) return;
    const std::uint64_t rid = c.request_id();
    const std::string claimed = c.worker().to_string(), scene = c.scene().to_string();
    const ControlView view{sender, claimed, rid, static_cast<std::uint32_t>(c.kind()), c.env_ids(), scene};
    if (auto rej = validate_control(view, sessions)) return reject(sender, rid, *rej);
    switch (c.kind()) {
      case msg::CONTROL_JOIN: {
        if (draining)
          return reject(sender, rid, {RejectCode::kNotServing, "join " + std::to_string(rid) + " from " + sender +
                                                                   ": server " + config.name + " is shutting down"});
        // A JOIN is idempotent by its request id: a worker re-sends it when no answer came (its first one may have
        // reached us before our reader knew its writer, and been dropped), and a repeat gets the same answer.
        if (const auto done = joined.find(sender); done != joined.end() && done->second.request_id == rid)
          return send_assignment(sender, rid, done->second.envs);
        if (std::any_of(pending_joins.begin(), pending_joins.end(),
                        [&](const PendingJoin& j) { return j.worker == sender && j.request_id == rid; }))
          return;
        // A join that would be refused now is refused at once, with no writer made (and deleted) for it.
        if (auto rej = sessions.check_join(sender, c.count())) return reject(sender, rid, *rej);
        // Its observation topic's writer, then hold the join until it and the answer writers have matched the
        // newcomer's readers (an answer written before is lost: VOLATILE), or the deadline passes.
        if (observations.find(sender) == observations.end()) {
          observations.emplace(sender, std::make_unique<ObservationWriter>(
                                           participant, dds::topics::observation_for(sender),
                                           dds::profiles::kObservationWriter, &wakeup,
                                           observation_data_sharing ? dds::DataSharingUse::kProfile
                                                                    : dds::DataSharingUse::kParticipant));
        }
        pending_joins.push_back({sender, rid, c.count(), Clock::now() + kJoinMatchWait});
        return;
      }
      case msg::CONTROL_RESET: return handle_reset();
      case msg::CONTROL_RELEASE:
        for (std::uint32_t env : c.env_ids()) sessions.release(sender, env);  // validated: all owned
        return;
      case msg::CONTROL_GOODBYE:
        sessions.leave(sender, LeaveReason::kGoodbye);
        observations.erase(sender);
        joined.erase(sender);
        return;
      case msg::CONTROL_ASSIGN: break;  // refused by validate_control
    }
  }

  bool answers_reach(const std::string& worker) const {
    const auto obs = observations.find(worker);
    return assignments.matched_participant(worker) && errors.matched_participant(worker) &&
           obs != observations.end() && obs->second->matched_participant(worker);
  }

  // A pending join is answered in two steps once the newcomer's readers are matched: the observation writer's
  // priming sample (prime()), then, when the worker's reader has acknowledged it (or after kPrimeWait), the ASSIGN.
  void handle_pending_joins() {
    const auto now = Clock::now();
    for (auto it = pending_joins.begin(); it != pending_joins.end();) {
      if (!it->primed && answers_reach(it->worker)) {
        prime(it->worker);
        it->primed = true;
        it->primed_at = now;
      }
      const bool waiting = it->primed ? !primed_acknowledged(it->worker) && now < it->primed_at + kPrimeWait
                                      : now < it->deadline;
      if (waiting) {
        ++it;
        continue;
      }
      if (!it->primed) log::warn("service", "worker ", it->worker, " has not matched every answer topic; joining anyway");
      join(*it);
      it = pending_joins.erase(it);
    }
  }

  bool primed_acknowledged(const std::string& worker) {
    const auto it = observations.find(worker);
    return it == observations.end() ||
           it->second->get()->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(0, 0)) ==
               eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK;
  }

  void join(const PendingJoin& j) {
    const SessionManager::JoinResult r = sessions.join(j.worker, j.count);
    if (r.rejection) {
      if (sessions.find(j.worker) == nullptr) observations.erase(j.worker);
      return reject(j.worker, j.request_id, *r.rejection);
    }
    joined[j.worker] = {j.request_id, r.assigned};
    send_assignment(j.worker, j.request_id, r.assigned);
  }

  // A reader of another DDS vendor may not take a new writer's first samples: Cyclone DDS 0.10 starts a VOLATILE
  // reader at the first heartbeat it gets from a writer it knows, and everything up to that heartbeat's last
  // sequence number is history it skips. The server's side matches first, so the worker's reader often dropped the
  // first batch's DATA (writer not known yet) and then took the heartbeat sent with it as that start: the first
  // reset's answer never arrived (issue 15, 10 of 10 runs). So the writer's first sample is this empty batch
  // (request_id 0, which answers nothing), and the ASSIGN waits until the worker's reader has acknowledged it:
  // from then on the reader is in step with the writer and every answer is new to it.
  void prime(const std::string& worker) {
    const auto it = observations.find(worker);
    if (it == observations.end()) return;
    msg::ObservationBatch& b = *batch;
    b.worker(worker);
    b.request_id(0);
    b.seq(0);
    b.step_time_us(0);
    b.envs().clear();
    if (!it->second->write(b)) log::warn("service", "could not prime the observation writer of ", worker);
  }

  void send_assignment(const std::string& worker, std::uint64_t request_id, const std::vector<EnvId>& envs) {
    if (!send_to_worker(worker, request_id, msg::CONTROL_ASSIGN, envs))
      log::warn("service", "could not send the assignment to ", worker);
  }

  // An EpisodeControl from this server to one worker on the assignment topic (ASSIGN, or a RELEASE of its envs).
  bool send_to_worker(const std::string& worker, std::uint64_t request_id, msg::ControlKind kind,
                      const std::vector<EnvId>& envs) {
    msg::EpisodeControl a;
    a.worker(worker);
    a.request_id(request_id);
    a.kind(kind);
    a.count(static_cast<std::uint32_t>(envs.size()));
    a.env_ids(std::vector<std::uint32_t>(envs.begin(), envs.end()));
    a.server(config.name.substr(0, 64));
    return assignments.write(a);
  }

  // drain(): every joined worker is told its environments are taken back; pending joins are refused.
  void start_draining() {
    draining = true;
    for (const PendingJoin& j : pending_joins)
      reject(j.worker, j.request_id,
             {RejectCode::kNotServing, "join " + std::to_string(j.request_id) + ": server " + config.name +
                                           " is shutting down"});
    pending_joins.clear();
    for (const WorkerId& w : sessions.workers()) {
      if (!send_to_worker(w, 0, msg::CONTROL_RELEASE, sessions.leave(w, LeaveReason::kShutdown)))
        log::warn("service", "could not tell worker ", w, " its environments are taken back");
      joined.erase(w);
    }
    log::info("service", config.name, " draining: its workers were told to move");
    publish_status();
    {
      std::lock_guard lock(drain_mutex);
      drained = true;
    }
    drain_cv.notify_all();
  }

  void handle_reset() {
    const msg::EpisodeControl& c = control_in;
    const std::uint64_t rid = c.request_id();
    const std::string who = "reset " + std::to_string(rid) + " from " + sender;
    const std::string scene = c.scene().to_string();  // the checks: validate_control
    if (sim == nullptr) return reject(sender, rid, {RejectCode::kNotServing, who + ": no simulator connected"});
    const std::vector<EnvId> envs(c.env_ids().begin(), c.env_ids().end());
    begin_batch(rid, 0);
    const auto t0 = Clock::now();
    try {
      for (EnvId env : envs) {
        sim->reset(env, scene.empty() ? pool.slot(env).scene : scene, c.episode_id());
        pool.start_episode(env, scene, c.episode_id());
      }
      sim->observe(envs, false, *batch);
    } catch (const Error& e) {  // e.g. a start pose off the navigable area: this request fails, serving goes on
      return reject(sender, rid, {RejectCode::kNotServing, who + ": " + e.what()});
    }
    finish_batch(t0);
  }

  // Everything the reader holds now, in arrival order (never waits for more: a lone worker's latency stays).
  void take_requests() {
    for (;;) {
      if (inbox_size == inbox.size()) inbox.emplace_back();
      Inbound& in = inbox[inbox_size];
      if (!requests.take(in.request, &in.sender, &in.times)) return;
      if (!addressed_here(in.request.server().to_string())) continue;
      in.taken_s = dds::wall_clock_s();
      ++inbox_size;
    }
  }

  // ServiceConfig::coalesce_window: takes more requests until every joined worker has one queued or time is up.
  void wait_for_other_workers(std::uint64_t& seen) {
    const auto deadline = Clock::now() + config.coalesce_window;
    for (;;) {
      std::size_t senders = 0;
      for (std::size_t i = 0; i < inbox_size; ++i) {
        bool first = true;
        for (std::size_t j = 0; j < i && first; ++j) first = inbox[j].sender != inbox[i].sender;
        senders += first ? 1 : 0;
      }
      const auto now = Clock::now();
      if (senders >= sessions.num_workers() || now >= deadline) return;
      seen = wakeup.wait_for(seen, std::chrono::duration_cast<std::chrono::microseconds>(deadline - now));
      take_requests();
    }
  }

  bool in_round(const std::string& worker) const {
    return std::any_of(round.begin(), round.end(), [&](std::size_t i) { return inbox[i].sender == worker; });
  }

  // Validates each queued request on its own (a rejection answers only that request) and steps the accepted ones
  // in rounds: a round holds at most one request per worker (its next one waits for the next round, so each
  // worker's requests keep their order) and at most max_envs_per_round environments.
  void serve_requests() {
    for (std::size_t i = 0; i < inbox_size; ++i) {
      const Inbound& in = inbox[i];
      if (in_round(in.sender)) step_round();
      if (!admit(in)) continue;
      if (round_envs + in.request.env_ids().size() > config.max_envs_per_round) step_round();
      round.push_back(i);
      round_envs += in.request.env_ids().size();
    }
    step_round();
    inbox_size = 0;
  }

  bool admit(const Inbound& in) {
    const msg::StepRequest& r = in.request;
    StepRequestView view;
    view.sender = in.sender;
    const std::string claimed = r.worker().to_string();
    view.claimed = claimed;
    view.request_id = r.request_id();
    view.seq = r.seq();
    view.env_ids = r.env_ids();
    view.actions = r.actions();
    if (auto rej = validate_step(view, sessions)) {
      reject(in.sender, r.request_id(), *rej);
      return false;
    }
    if (sim == nullptr) {
      reject(in.sender, r.request_id(),
             {RejectCode::kNotServing,
              "step request " + std::to_string(r.request_id()) + " from " + in.sender + ": no simulator connected"});
      return false;
    }
    sessions.find(in.sender)->last_seq = r.seq();
    return true;
  }

  // Steps the round's requests in one simulator step when the seam can (else one step per request), then
  // publishes each worker's batch on its own topic.
  void step_round() {
    if (round.empty()) return;
    while (round_batches.size() < round.size()) round_batches.push_back(std::make_unique<msg::ObservationBatch>());
    slices.clear();
    for (std::size_t k = 0; k < round.size(); ++k) {
      const Inbound& in = inbox[round[k]];
      msg::ObservationBatch& b = *round_batches[k];
      b.worker(in.sender);
      b.request_id(in.request.request_id());
      b.seq(in.request.seq());
      b.envs().clear();
      slices.push_back({in.request.env_ids(), in.request.actions(), in.request.want_supervision(), &b});
    }
    bool coalesced = false;
    const auto t0 = Clock::now();
    if (round.size() > 1) {
      try {
        coalesced = sim->step_coalesced(slices);
      } catch (const Error& e) {  // nothing was stepped: step each request alone so only the bad one fails
        log::warn("service", "coalesced step of ", round.size(), " requests failed (", e.what(),
                  "); stepping them one by one");
      }
    }
    if (coalesced) {
      const double step_us = std::chrono::duration<double, std::micro>(Clock::now() - t0).count();
      busy_us += static_cast<std::uint64_t>(step_us);
      ++step_rounds;
      ++coalesced_rounds;
      coalesced_requests += round.size();
      for (std::size_t k = 0; k < round.size(); ++k) count_stepped(inbox[round[k]], step_us);
      refresh_stats();  // before the replies, so a client that saw its batch sees the counts
      for (std::size_t k = 0; k < round.size(); ++k) publish(inbox[round[k]], *round_batches[k], step_us);
    } else {
      for (std::size_t k = 0; k < round.size(); ++k) step_alone(inbox[round[k]], *round_batches[k]);
    }
    round.clear();
    round_envs = 0;
  }

  void step_alone(const Inbound& in, msg::ObservationBatch& b) {
    const msg::StepRequest& r = in.request;
    b.envs().clear();
    const auto t0 = Clock::now();
    try {
      sim->step(r.env_ids(), r.actions(), r.want_supervision(), b);
    } catch (const Error& e) {
      return reject(in.sender, r.request_id(),
                    {RejectCode::kNotServing,
                     "step request " + std::to_string(r.request_id()) + " from " + in.sender + ": " + e.what()});
    }
    const double step_us = std::chrono::duration<double, std::micro>(Clock::now() - t0).count();
    busy_us += static_cast<std::uint64_t>(step_us);
    ++step_rounds;
    count_stepped(in, step_us);
    refresh_stats();
    publish(in, b, step_us);
  }

  void count_stepped(const Inbound& in, double step_us) {
    const std::size_t n = in.request.env_ids().size();
    if (Session* s = sessions.find(in.sender)) s->steps += n;
    steps += n;
    ++stages.requests;
    stages.request_transit_us += 1e6 * (in.times.reception_s - in.times.source_s);
    stages.queued_us += 1e6 * (in.taken_s - in.times.reception_s);
    stages.step_us += step_us;
  }

  // Serially on the service thread. Writing a round's batches in parallel (one TBB task per worker's writer) was
  // measured: more CPU per env step (pool wake-ups and spinning) and no throughput on 2 cores (docs/DDS.md).
  void publish(const Inbound& in, msg::ObservationBatch& b, double step_us) {
    b.step_time_us(static_cast<std::uint32_t>(step_us));
    const auto w0 = Clock::now();
    const auto it = observations.find(in.sender);  // validated requests come from joined workers
    if (it == observations.end() || !it->second->write(b)) {
      log::warn("service", "could not send observations to ", in.sender);
    }
    stages.publish_us += std::chrono::duration<double, std::micro>(Clock::now() - w0).count();
  }

  void begin_batch(std::uint64_t rid, std::uint64_t seq) {
    batch->worker(sender);
    batch->request_id(rid);
    batch->seq(seq);
    batch->envs().clear();
  }

  // Sends the batch; returns how long write() took (us).
  double finish_batch(Clock::time_point t0) {
    const auto us = std::chrono::duration_cast<std::chrono::microseconds>(Clock::now() - t0).count();
    busy_us += static_cast<std::uint64_t>(us);
    batch->step_time_us(static_cast<std::uint32_t>(us));
    refresh_stats();
    const auto w0 = Clock::now();
    // Step and reset requests come only from joined workers (validated), which have their writer.
    const auto it = observations.find(sender);
    if (it == observations.end() || !it->second->write(*batch)) {
      log::warn("service", "could not send observations to ", sender);
    }
    return std::chrono::duration<double, std::micro>(Clock::now() - w0).count();
  }

  void publish_status() {
    msg::ServerStatus st;
    st.server(config.name.substr(0, 63));
    st.envs_total(static_cast<std::uint32_t>(pool.num_envs()));
    last_status_free = draining ? 0 : pool.num_free();
    st.envs_free(static_cast<std::uint32_t>(last_status_free));
    st.draining(draining);
    st.envs_assigned(static_cast<std::uint32_t>(pool.num_assigned()));
    st.workers(static_cast<std::uint32_t>(sessions.num_workers()));
    for (const std::string& id : pool.scenes()) st.scenes().push_back(id);  // all: validate() bounds them
    const auto now = Clock::now();
    const double wall_us = std::chrono::duration<double, std::micro>(now - last_status).count();
    st.load(wall_us > 0 ? static_cast<float>(static_cast<double>(busy_us) / wall_us) : 0.0f);
    st.steps_total(steps);
    st.camera_height_m(static_cast<float>(config.camera_height_m));
    st.camera_hfov_deg(static_cast<float>(config.camera_hfov_deg));
    busy_us = 0;
    last_status = now;
    status.write(st);
  }

  void refresh_stats() {
    std::lock_guard lock(stats_mutex);
    stats.envs_total = pool.num_envs();
    stats.envs_free = pool.num_free();
    stats.envs_assigned = pool.num_assigned();
    stats.workers = sessions.num_workers();
    stats.steps = steps;
    stats.rejections = rejections;
    stats.addressed_elsewhere = addressed_elsewhere;
    stats.draining = draining;
    stats.stages = stages;
    stats.step_rounds = step_rounds;
    stats.coalesced_rounds = coalesced_rounds;
    stats.coalesced_requests = coalesced_requests;
    stats.observation_writers = observations.size();
    stats.observation_readers = 0;
    for (const auto& [worker, w] : observations) stats.observation_readers += static_cast<std::size_t>(w->matched());
  }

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

DdsService::DdsService(ServiceConfig config, SimulatorSeam* simulator) {
  config.validate();
  impl_ = std::make_unique<Impl>(std::move(config), simulator);
  log::info("service", impl_->config.name, " serving ", impl_->pool.num_envs(), " environments on domain ",
            impl_->config.dds.domain_id, simulator == nullptr ? " (no simulator connected)" : "");
}

DdsService::~DdsService() { stop(); }

void DdsService::start() {
  if (impl_->thread.joinable()) return;
  impl_->stopping.store(false);
  impl_->thread = std::thread([this] {
    try {
      impl_->run();
    } catch (const std::exception& e) {
      log::error("service", "service thread stopped: ", e.what());
    }
  });
}

void DdsService::drain(std::chrono::milliseconds timeout) {
  if (!impl_->thread.joinable()) return;
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  impl_->drain_requested.store(true);
  impl_->wakeup.notify();
  {
    std::unique_lock lock(impl_->drain_mutex);
    impl_->drain_cv.wait_until(lock, deadline, [&] { return impl_->drained; });
  }
  const auto left = std::chrono::duration_cast<std::chrono::nanoseconds>(deadline - std::chrono::steady_clock::now());
  if (left.count() > 0) {
    // The releases are reliable: wait until every worker's reader has them (or the time is up).
    impl_->assignments.get()->wait_for_acknowledgments(
        eprosima::fastrtps::Duration_t(static_cast<std::int32_t>(left.count() / 1'000'000'000),
                                       static_cast<std::uint32_t>(left.count() % 1'000'000'000)));
  }
}

void DdsService::stop() {
  if (!impl_ || !impl_->thread.joinable()) return;
  impl_->stopping.store(true);
  impl_->wakeup.notify();
  impl_->thread.join();
}

ServiceStats DdsService::stats() const {
  std::lock_guard lock(impl_->stats_mutex);
  return impl_->stats;
}

const std::string& DdsService::participant_id() const { return impl_->participant.guid_prefix(); }

}  // namespace ans::service
