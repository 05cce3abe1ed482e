#include "server/service/dds_service.h"

#include <algorithm>
#include <atomic>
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
  struct PendingJoin {
    std::string worker;
    std::uint64_t request_id = 0;
    std::uint32_t count = 0;
    Clock::time_point deadline;
  };
  static constexpr std::chrono::milliseconds kJoinMatchWait{2000};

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
      seen = wakeup.wait_for(seen, std::chrono::milliseconds(50));
      handle_peer_notes();
      while (controls.take(control_in, &sender)) handle_control();
      handle_pending_joins();
      while (requests.take(request_in, &sender, &request_times)) {
        taken_s = dds::wall_clock_s();
        handle_step();
      }
      if (Clock::now() >= next_status) {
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
    refresh_stats();  // before the reply, so a client that saw the reply sees the count
    if (!errors.write(e)) log::warn("service", "could not send the error reply to ", worker);
  }

  void handle_control() {
    const msg::EpisodeControl& c = control_in;
    const std::uint64_t rid = c.request_id();
    const std::string who = "control " + std::to_string(rid) + " from " + sender;
    if (c.worker().to_string() != sender) {
      return reject(sender, rid,
                    {RejectCode::kNotOwner, who + ": claims to be worker '" + c.worker().to_string() + "'"});
    }
    if (c.env_ids().size() > msg::kMaxEnvsPerBatch) {
      return reject(sender, rid, {RejectCode::kOversize, who + ": " + std::to_string(c.env_ids().size()) +
                                                             " env ids, at most " +
                                                             std::to_string(msg::kMaxEnvsPerBatch)});
    }
    switch (c.kind()) {
      case msg::CONTROL_JOIN:
        // Its observation topic's writer, then hold the join until it and the answer writers have matched the
        // newcomer's readers (an answer written before is lost: VOLATILE), or the deadline passes.
        if (observations.find(sender) == observations.end()) {
          observations.emplace(sender, std::make_unique<ObservationWriter>(
                                           participant, dds::topics::observation_for(sender),
                                           dds::profiles::kObservationWriter, &wakeup));
        }
        pending_joins.push_back({sender, rid, c.count(), Clock::now() + kJoinMatchWait});
        return;
      case msg::CONTROL_RESET: return handle_reset();
      case msg::CONTROL_RELEASE:
        for (std::uint32_t env : c.env_ids()) {
          if (!sessions.release(sender, env)) {
            return reject(sender, rid, {RejectCode::kNotOwner,
                                        who + ": environment " + std::to_string(env) + " is not assigned to it"});
          }
        }
        return;
      case msg::CONTROL_GOODBYE:
        sessions.leave(sender, LeaveReason::kGoodbye);
        observations.erase(sender);
        return;
      case msg::CONTROL_ASSIGN: break;
    }
    reject(sender, rid, {RejectCode::kMalformed, who + ": control kind " + std::to_string(c.kind()) +
                                                     " is not a worker request"});
  }

  bool answers_reach(const std::string& worker) const {
    const auto obs = observations.find(worker);
    return assignments.matched_participant(worker) && errors.matched_participant(worker) &&
           obs != observations.end() && obs->second->matched_participant(worker);
  }

  void handle_pending_joins() {
    const auto now = Clock::now();
    for (auto it = pending_joins.begin(); it != pending_joins.end();) {
      const bool reachable = answers_reach(it->worker);
      if (!reachable && now < it->deadline) {
        ++it;
        continue;
      }
      if (!reachable) log::warn("service", "worker ", it->worker, " has not matched every answer topic; joining anyway");
      join(*it);
      it = pending_joins.erase(it);
    }
  }

  void join(const PendingJoin& j) {
    const SessionManager::JoinResult r = sessions.join(j.worker, j.count);
    if (r.rejection) {
      if (sessions.find(j.worker) == nullptr) observations.erase(j.worker);
      return reject(j.worker, j.request_id, *r.rejection);
    }
    msg::EpisodeControl a;
    a.worker(j.worker);
    a.request_id(j.request_id);
    a.kind(msg::CONTROL_ASSIGN);
    a.count(static_cast<std::uint32_t>(r.assigned.size()));
    a.env_ids(std::vector<std::uint32_t>(r.assigned.begin(), r.assigned.end()));
    if (!assignments.write(a)) log::warn("service", "could not send the assignment to ", j.worker);
  }

  void handle_reset() {
    const msg::EpisodeControl& c = control_in;
    const std::uint64_t rid = c.request_id();
    const std::string who = "reset " + std::to_string(rid) + " from " + sender;
    if (sessions.find(sender) == nullptr) return reject(sender, rid, {RejectCode::kNoSession, who + ": not joined"});
    if (c.env_ids().empty()) return reject(sender, rid, {RejectCode::kMalformed, who + ": no environment"});
    for (std::uint32_t env : c.env_ids()) {
      if (!pool.contains(env)) {
        return reject(sender, rid, {RejectCode::kUnknownEnv, who + ": unknown environment id " + std::to_string(env)});
      }
      if (!pool.owns(sender, env)) {
        return reject(sender, rid, {RejectCode::kNotOwner,
                                    who + ": environment " + std::to_string(env) + " is not assigned to it"});
      }
    }
    const std::string scene = c.scene().to_string();
    if (!scene.empty() && std::find(pool.scenes().begin(), pool.scenes().end(), scene) == pool.scenes().end()) {
      return reject(sender, rid, {RejectCode::kMalformed, who + ": scene '" + scene + "' is not served here"});
    }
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

  void handle_step() {
    const msg::StepRequest& r = request_in;
    StepRequestView view;
    view.sender = sender;
    const std::string claimed = r.worker().to_string();
    view.claimed = claimed;
    view.request_id = r.request_id();
    view.seq = r.seq();
    view.env_ids = r.env_ids();
    view.actions = r.actions();
    if (auto rej = validate_step(view, sessions)) return reject(sender, r.request_id(), *rej);
    if (sim == nullptr) {
      return reject(sender, r.request_id(),
                    {RejectCode::kNotServing,
                     "step request " + std::to_string(r.request_id()) + " from " + sender + ": no simulator connected"});
    }
    Session* s = sessions.find(sender);
    s->last_seq = r.seq();
    begin_batch(r.request_id(), r.seq());
    const auto t0 = Clock::now();
    try {
      sim->step(r.env_ids(), r.actions(), r.want_supervision(), *batch);
    } catch (const Error& e) {
      return reject(sender, r.request_id(),
                    {RejectCode::kNotServing,
                     "step request " + std::to_string(r.request_id()) + " from " + sender + ": " + e.what()});
    }
    s->steps += r.env_ids().size();
    steps += r.env_ids().size();
    const double step_us = std::chrono::duration<double, std::micro>(Clock::now() - t0).count();
    const double publish_us = finish_batch(t0);
    ++stages.requests;
    stages.request_transit_us += 1e6 * (request_times.reception_s - request_times.source_s);
    stages.queued_us += 1e6 * (taken_s - request_times.reception_s);
    stages.step_us += step_us;
    stages.publish_us += publish_us;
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
    st.envs_free(static_cast<std::uint32_t>(pool.num_free()));
    st.envs_assigned(static_cast<std::uint32_t>(pool.num_assigned()));
    st.workers(static_cast<std::uint32_t>(sessions.num_workers()));
    for (std::size_t i = 0; i < pool.scenes().size() && i < 64; ++i) st.scenes().push_back(pool.scenes()[i]);
    const auto now = Clock::now();
    const double wall_us = std::chrono::duration<double, std::micro>(now - last_status).count();
    st.load(wall_us > 0 ? static_cast<float>(static_cast<double>(busy_us) / wall_us) : 0.0f);
    st.steps_total(steps);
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
    stats.stages = stages;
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
  std::map<std::string, std::unique_ptr<ObservationWriter>> observations;
  std::string sender;
  dds::SampleTimes request_times;
  double taken_s = 0.0;
  StageTotals stages;
  std::vector<PendingJoin> pending_joins;
  msg::StepRequest request_in;
  msg::EpisodeControl control_in;
  std::unique_ptr<msg::ObservationBatch> batch = std::make_unique<msg::ObservationBatch>();
  std::uint64_t steps = 0;
  std::uint64_t rejections = 0;
  std::uint64_t busy_us = 0;
  Clock::time_point last_status = Clock::now();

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
