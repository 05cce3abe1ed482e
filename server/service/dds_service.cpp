#include "server/service/dds_service.h"

#include <algorithm>

#include "common/error.h"
#include "common/log.h"
#include "dds/topics.h"
#include "server/service/dds_service_impl.h"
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

DdsService::Impl::Impl(ServiceConfig c, SimulatorSeam* s)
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

void DdsService::Impl::run() {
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
    const std::size_t free_now = draining ? 0 : sessions.available(reserved_by_pending());
    if (Clock::now() >= next_status || (free_now != last_status_free && Clock::now() >= last_status + kStatusMinGap)) {
      publish_status();
      next_status = Clock::now() + config.status_period;
    }
    refresh_stats();
  }
}

void DdsService::Impl::handle_peer_notes() {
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

void DdsService::Impl::reject(const std::string& worker, std::uint64_t request_id, const Rejection& r) {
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
bool DdsService::Impl::addressed_here(const std::string& addressee) {
  if (addressee.empty() || addressee == config.name) return true;
  ++addressed_elsewhere;
  return false;
}

void DdsService::Impl::publish_status() {
  msg::ServerStatus st;
  st.server(config.name.substr(0, 63));
  st.envs_total(static_cast<std::uint32_t>(pool.num_envs()));
  last_status_free = draining ? 0 : sessions.available(reserved_by_pending());  // less what pending joins hold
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

void DdsService::Impl::refresh_stats() {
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
