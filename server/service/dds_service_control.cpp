// DdsService: joins (admission, priming, the ASSIGN), releases, goodbyes and the drain.
#include <algorithm>

#include "common/log.h"
#include "dds/topics.h"
#include "server/service/dds_service_impl.h"
#include "server/service/request_validator.h"

namespace ans::service {

using Clock = std::chrono::steady_clock;

void DdsService::Impl::handle_control() {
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
      // A new request id from a worker whose join is still pending here: it gave up on that one (no answer in its
      // time) and asks again; the new one replaces it, so the worker is never granted both.
      std::erase_if(pending_joins, [&](const PendingJoin& j) { return j.worker == sender; });
      // A join that would be refused now is refused at once, with no writer made (and deleted) for it. The envs
      // promised to joins still pending are not free for it: two joins are never both accepted for one env.
      const std::size_t others = reserved_by_pending();
      if (auto rej = sessions.check_join(sender, c.count(), c.min_count(), others)) return reject(sender, rid, *rej);
      // Its observation topic's writer, then hold the join until it and the answer writers have matched the
      // newcomer's readers (an answer written before is lost: VOLATILE), or the deadline passes.
      if (observations.find(sender) == observations.end()) {
        observations.emplace(sender, std::make_unique<ObservationWriter>(
                                         participant, dds::topics::observation_for(sender),
                                         dds::profiles::kObservationWriter, &wakeup,
                                         observation_data_sharing ? dds::DataSharingUse::kProfile
                                                                  : dds::DataSharingUse::kParticipant));
      }
      const std::size_t promised = std::min<std::size_t>(c.count(), sessions.available(others));
      pending_joins.push_back({sender, rid, c.count(), c.min_count(), promised, Clock::now() + kJoinMatchWait});
      return;
    }
    case msg::CONTROL_RESET: return handle_reset();
    case msg::CONTROL_RELEASE:
      for (std::uint32_t env : c.env_ids()) sessions.release(sender, env);  // validated: all owned
      return;
    case msg::CONTROL_GOODBYE:
      // Also a worker that gave up on a join here and went elsewhere: its pending join is cancelled.
      std::erase_if(pending_joins, [&](const PendingJoin& j) { return j.worker == sender; });
      sessions.leave(sender, LeaveReason::kGoodbye);
      observations.erase(sender);
      joined.erase(sender);
      return;
    case msg::CONTROL_ASSIGN: break;  // refused by validate_control
  }
}

std::size_t DdsService::Impl::reserved_by_pending() const {
  std::size_t n = 0;
  for (const PendingJoin& j : pending_joins) n += j.promised;
  return n;
}

bool DdsService::Impl::answers_reach(const std::string& worker) const {
  const auto obs = observations.find(worker);
  return assignments.matched_participant(worker) && errors.matched_participant(worker) &&
         obs != observations.end() && obs->second->matched_participant(worker);
}

// A pending join is answered in two steps once the newcomer's readers are matched: the observation writer's
// priming sample (prime()), then, when the worker's reader has acknowledged it (or after kPrimeWait), the ASSIGN.
void DdsService::Impl::handle_pending_joins() {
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

bool DdsService::Impl::primed_acknowledged(const std::string& worker) {
  const auto it = observations.find(worker);
  return it == observations.end() ||
         it->second->get()->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(0, 0)) ==
             eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK;
}

void DdsService::Impl::join(const PendingJoin& j) {
  // Still in pending_joins: what the others were promised is the total less its own promise.
  const SessionManager::JoinResult r =
      sessions.join(j.worker, j.count, j.min_count, reserved_by_pending() - j.promised);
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
void DdsService::Impl::prime(const std::string& worker) {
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

void DdsService::Impl::send_assignment(const std::string& worker, std::uint64_t request_id,
                                       const std::vector<EnvId>& envs) {
  if (!send_to_worker(worker, request_id, msg::CONTROL_ASSIGN, envs))
    log::warn("service", "could not send the assignment to ", worker);
}

// An EpisodeControl from this server to one worker on the assignment topic (ASSIGN, or a RELEASE of its envs).
bool DdsService::Impl::send_to_worker(const std::string& worker, std::uint64_t request_id, msg::ControlKind kind,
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
void DdsService::Impl::start_draining() {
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

}  // namespace ans::service
