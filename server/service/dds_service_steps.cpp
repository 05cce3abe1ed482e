// DdsService: resets, step requests stepped in rounds, the observation batches sent back.
#include <algorithm>

#include "common/error.h"
#include "common/log.h"
#include "dds/topics.h"
#include "server/service/dds_service_impl.h"
#include "server/service/request_validator.h"

namespace ans::service {

using Clock = std::chrono::steady_clock;

void DdsService::Impl::handle_reset() {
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
void DdsService::Impl::take_requests() {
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
void DdsService::Impl::wait_for_other_workers(std::uint64_t& seen) {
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

bool DdsService::Impl::in_round(const std::string& worker) const {
  return std::any_of(round.begin(), round.end(), [&](std::size_t i) { return inbox[i].sender == worker; });
}

// Validates each queued request on its own (a rejection answers only that request) and steps the accepted ones
// in rounds: a round holds at most one request per worker (its next one waits for the next round, so each
// worker's requests keep their order) and at most max_envs_per_round environments.
void DdsService::Impl::serve_requests() {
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

bool DdsService::Impl::admit(const Inbound& in) {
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
void DdsService::Impl::step_round() {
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

void DdsService::Impl::step_alone(const Inbound& in, msg::ObservationBatch& b) {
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

void DdsService::Impl::count_stepped(const Inbound& in, double step_us) {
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
void DdsService::Impl::publish(const Inbound& in, msg::ObservationBatch& b, double step_us) {
  b.step_time_us(static_cast<std::uint32_t>(step_us));
  const auto w0 = Clock::now();
  const auto it = observations.find(in.sender);  // validated requests come from joined workers
  if (it == observations.end() || !it->second->write(b)) {
    log::warn("service", "could not send observations to ", in.sender);
  }
  stages.publish_us += std::chrono::duration<double, std::micro>(Clock::now() - w0).count();
}

void DdsService::Impl::begin_batch(std::uint64_t rid, std::uint64_t seq) {
  batch->worker(sender);
  batch->request_id(rid);
  batch->seq(seq);
  batch->envs().clear();
}

// Sends the batch; returns how long write() took (us).
double DdsService::Impl::finish_batch(Clock::time_point t0) {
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

}  // namespace ans::service
