#include "server/service/worker_client.h"

#include <algorithm>
#include <atomic>
#include <map>
#include <mutex>
#include <set>
#include <thread>

#include "common/log.h"
#include "dds/endpoint.h"
#include "dds/participant.h"
#include "dds/topics.h"
#include "idl/controlPubSubTypes.h"
#include "idl/stepPubSubTypes.h"

namespace ans::service {
namespace {
using Clock = std::chrono::steady_clock;

// await()'s timeout, told apart so join() can send its request again; for any other request the server is lost.
struct NoAnswer : ServerLost {
  using ServerLost::ServerLost;
};
// A join the server refused (its reason), told apart from a join nobody answered.
struct Refused : Error {
  Refused(const std::string& what, std::string why) : Error(what), reason(std::move(why)) {}
  std::string reason;  // the server's
};

// A status older than this (its server stopped publishing) is not a server to choose: 5 status periods.
constexpr std::chrono::seconds kStatusStale{5};
}  // namespace

bool ServerChoice::suits(const ServerInfo& s) const {
  if (!name.empty() && s.name != name) return false;
  if (s.draining) return false;
  for (const std::string& scene : scenes)
    if (std::find(s.scenes.begin(), s.scenes.end(), scene) == s.scenes.end()) return false;
  return true;
}

struct WorkerClient::Impl {
  explicit Impl(const dds::DdsConfig& config)
      : participant(config),
        on_peer([this](const std::string& peer, dds::PeerEvent e) { peer_event(peer, e); }),
        requests(participant, dds::topics::kStepRequest, dds::profiles::kRequestWriter),
        controls(participant, dds::topics::kControl, dds::profiles::kControlWriter),
        // This worker's own observation topic: no other worker's batch is ever sent here. Not watched for the
        // server's departure: a server deletes that writer when the worker leaves it, and lives on.
        observations(participant, dds::topics::observation_for(participant.guid_prefix()),
                     dds::profiles::kObservationReader, &wakeup),
        assignments(participant, dds::topics::kAssignment, dds::profiles::kControlReader, &wakeup, on_peer,
                    participant.guid_prefix()),
        errors(participant, dds::topics::kError, dds::profiles::kErrorReader, &wakeup, on_peer,
               participant.guid_prefix()),
        status(participant, dds::topics::kStatus, dds::profiles::kStatusReader, &wakeup, on_peer) {}

  // On a Fast DDS thread. A server participant that left (lease expired: killed, host down, SIGSTOPped) or whose
  // writers lost liveliness; a new match of it (restarted, or a late endpoint) clears that.
  void peer_event(const std::string& peer, dds::PeerEvent e) {
    {
      std::lock_guard lock(peers_mutex);
      if (e == dds::PeerEvent::kMatched) {
        gone.erase(peer);
      } else {
        gone.insert(peer);
        if (peer == server_participant && !lost.load()) {
          lost_reason = e == dds::PeerEvent::kLivelinessLost ? "its liveliness was lost" : "its participant left";
          lost.store(true);
        }
      }
    }
    wakeup.notify();
  }

  void watch(const std::string& participant_id) {
    std::lock_guard lock(peers_mutex);
    server_participant = participant_id;
    lost.store(false);
    lost_reason.clear();
  }

  // Takes every status that arrived into `known` (latest per server).
  void refresh_servers() {
    msg::ServerStatus st;
    std::string sender;
    while (status.take(st, &sender)) {
      Known& k = known[st.server().to_string()];
      k.seen = Clock::now();
      ServerInfo& info = k.info;
      info.name = st.server().to_string();
      info.participant = sender;
      info.envs_total = st.envs_total();
      info.envs_free = st.envs_free();
      info.envs_assigned = st.envs_assigned();
      info.workers = st.workers();
      info.scenes.clear();
      for (const auto& s : st.scenes()) info.scenes.push_back(s.to_string());
      info.load = st.load();
      info.steps_total = st.steps_total();
      info.draining = st.draining();
      info.camera_height_m = st.camera_height_m();
      info.camera_hfov_deg = st.camera_hfov_deg();
    }
  }

  std::vector<ServerInfo> alive_servers() {
    refresh_servers();
    std::vector<ServerInfo> out;
    std::lock_guard lock(peers_mutex);
    const auto now = Clock::now();
    for (const auto& [name, k] : known)
      if (gone.count(k.info.participant) == 0 && now - k.seen < kStatusStale) out.push_back(k.info);
    return out;
  }

  // Waits for the answer to `rid` from `server`: an observation batch (into out), an assignment (into assignment)
  // or an error. Returns the rejection for errors; throws ServerLost when that server is gone, NoAnswer on timeout.
  std::optional<Rejection> await(std::uint64_t rid, const std::string& server, bool joined, msg::ObservationBatch* out,
                                 msg::EpisodeControl* assignment, std::chrono::milliseconds timeout) {
    const auto deadline = Clock::now() + timeout;
    const std::string& me = participant.guid_prefix();
    auto from_server = [&](const std::string& s) { return s.empty() || server.empty() || s == server; };
    std::uint64_t seen = wakeup.count();
    msg::ErrorReply err;
    for (;;) {
      if (joined && lost.load()) {
        std::lock_guard lock(peers_mutex);
        throw ServerLost("server " + server + " is gone (" + lost_reason + ")");
      }
      while (errors.take(err)) {
        if (err.worker() != me || err.request_id() != rid || !from_server(err.server().to_string())) continue;
        Rejection r{static_cast<RejectCode>(err.code()), err.reason().to_string()};
        // A server that no longer knows a joined worker was restarted (or drained): the session is gone there.
        if (joined && r.code == RejectCode::kNoSession)
          throw ServerLost("server " + server + " no longer knows this worker: " + r.reason);
        return r;
      }
      if (out != nullptr) {
        dds::SampleTimes times;
        while (observations.take(*out, nullptr, &times)) {
          if (out->worker() == me && out->request_id() == rid) {
            timing.batch_source_s = times.source_s;
            timing.batch_received_s = times.reception_s;
            timing.batch_taken_s = dds::wall_clock_s();
            return std::nullopt;
          }
        }
      }
      while (assignments.take(control_in)) {
        if (control_in.worker() != me || !from_server(control_in.server().to_string())) continue;
        if (control_in.kind() == msg::CONTROL_RELEASE && joined) {
          throw ServerLost("server " + server + " took its environments back (it is shutting down)");
        }
        if (assignment != nullptr && control_in.kind() == msg::CONTROL_ASSIGN && control_in.request_id() == rid) {
          *assignment = control_in;
          return std::nullopt;
        }
      }
      const auto now = Clock::now();
      if (now >= deadline) {
        throw NoAnswer("worker " + me + ": no answer from server " + (server.empty() ? "(any)" : server) +
                       " to request " + std::to_string(rid) + " within " + std::to_string(timeout.count()) + " ms");
      }
      // peer_event() notifies too, so a lost server ends the wait at once.
      seen = wakeup.wait_for(seen, std::chrono::duration_cast<std::chrono::microseconds>(deadline - now));
    }
  }

  struct Known {
    ServerInfo info;
    Clock::time_point seen;
  };

  dds::Participant participant;
  dds::Wakeup wakeup;
  std::mutex peers_mutex;
  std::set<std::string> gone;      // participants that left or lost liveliness (until they match again)
  std::string server_participant;  // the joined server's
  std::string lost_reason;
  std::atomic<bool> lost{false};
  dds::PeerCallback on_peer;
  dds::Writer<msg::StepRequestPubSubType> requests;
  dds::Writer<msg::EpisodeControlPubSubType> controls;
  dds::Reader<msg::ObservationBatchPubSubType> observations;
  dds::Reader<msg::EpisodeControlPubSubType> assignments;
  dds::Reader<msg::ErrorReplyPubSubType> errors;
  dds::Reader<msg::ServerStatusPubSubType> status;
  std::map<std::string, Known> known;  // by server name
  msg::EpisodeControl control_in;
  StepTiming timing;
};

WorkerClient::WorkerClient(const dds::DdsConfig& config) : impl_(std::make_unique<Impl>(config)) {}

WorkerClient::~WorkerClient() {
  if (joined_) {
    try {
      goodbye();
    } catch (const std::exception& e) {
      log::warn("worker", "goodbye failed: ", e.what());
    }
  }
}

const WorkerId& WorkerClient::id() const { return impl_->participant.guid_prefix(); }

bool WorkerClient::wait_for_server(std::chrono::milliseconds timeout) {
  const auto deadline = Clock::now() + timeout;
  auto left = [&] {
    return std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
  };
  // Not the observation reader: the server makes this worker's observation writer when it joins (join()).
  return impl_->requests.wait_for_matched(1, left()) && impl_->controls.wait_for_matched(1, left()) &&
         impl_->assignments.wait_for_matched(1, left()) && impl_->errors.wait_for_matched(1, left());
}

std::vector<ServerInfo> WorkerClient::servers() { return impl_->alive_servers(); }

std::vector<EnvId> WorkerClient::join(std::size_t count, std::chrono::milliseconds timeout) {
  if (joined_) return send_join(next_request_id(), count, timeout);
  const auto deadline = Clock::now() + timeout;
  std::string reasons;
  // One request id for every try: a server that granted it but whose answer was late (a loaded machine) answers a
  // repeat with the same environments; a new id would be granted again, and the worker hold twice its share.
  const std::uint64_t request_id = next_request_id();
  for (std::chrono::milliseconds backoff{250};; backoff = std::min<std::chrono::milliseconds>(backoff * 2, std::chrono::seconds(2))) {
    // Statuses arrive after matching (TRANSIENT_LOCAL, one per server): wait for a suitable one, then briefly for
    // the status of every server whose status writer has matched, so the choice sees them all.
    std::vector<ServerInfo> candidates;
    std::uint64_t seen = impl_->wakeup.count();
    std::optional<Clock::time_point> first_seen;
    for (;;) {
      const std::vector<ServerInfo> alive = impl_->alive_servers();
      candidates.clear();
      for (const ServerInfo& s : alive)
        if (choice_.suits(s)) candidates.push_back(s);
      const auto now = Clock::now();
      if (!candidates.empty() && !first_seen) first_seen = now;
      const bool all_in = static_cast<int>(alive.size()) >= impl_->status.matched();
      if ((first_seen && (all_in || now - *first_seen > std::chrono::milliseconds(500))) || now >= deadline) break;
      seen = impl_->wakeup.wait_for(seen, std::chrono::milliseconds(50));
    }
    if (candidates.empty()) {
      std::string seen_names;
      for (const ServerInfo& s : impl_->alive_servers())
        seen_names += (seen_names.empty() ? "" : ", ") + s.name + (s.draining ? " (draining)" : "");
      throw Error("worker " + id() + ": no server " + (choice_.name.empty() ? "" : "named " + choice_.name + " ") +
                  (choice_.scenes.empty() ? "" : "serving the " + std::to_string(choice_.scenes.size()) + " scenes asked ") +
                  "published its status within " + std::to_string(timeout.count()) + " ms" +
                  (seen_names.empty() ? "" : (reasons.empty() ? "; seen: " : "; now: ") + seen_names) +
                  (reasons.empty() ? "" : "; earlier: " + reasons));
    }
    // Those with enough free envs first, most free first.
    std::stable_sort(candidates.begin(), candidates.end(), [&](const ServerInfo& a, const ServerInfo& b) {
      const bool fa = a.envs_free >= count, fb = b.envs_free >= count;
      return fa != fb ? fa : a.envs_free > b.envs_free;
    });
    reasons.clear();
    for (const ServerInfo& s : candidates) {
      server_ = s.name;
      impl_->watch(s.participant);
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
      try {
        return send_join(request_id, count, std::max(left, std::chrono::milliseconds(1000)));
      } catch (const Refused& e) {
        reasons += std::string(reasons.empty() ? "" : "; ") + s.name + ": " + e.reason;
      } catch (const NoAnswer&) {
        reasons += std::string(reasons.empty() ? "" : "; ") + s.name + ": no answer";
      }
    }
    server_.clear();
    // Every server known now refused: another one's status may still be on its way, or envs come free. Again
    // until the deadline.
    if (Clock::now() + backoff >= deadline)
      throw Error("worker " + id() + ": no server gave " + std::to_string(count) + " environments (" + reasons + ")");
    std::this_thread::sleep_for(backoff);
  }
}

std::vector<EnvId> WorkerClient::send_join(std::uint64_t request_id, std::size_t count,
                                           std::chrono::milliseconds timeout) {
  msg::EpisodeControl c;
  c.worker(id());
  c.request_id(request_id);
  c.kind(msg::CONTROL_JOIN);
  c.count(static_cast<std::uint32_t>(count));
  c.server(server_);
  msg::EpisodeControl assignment;
  // Matching is not symmetric in time: our writer may know the server's control reader before that reader knows
  // our writer, and a VOLATILE reader drops what came before. So the JOIN is sent again (same request id: the
  // server answers a repeat with the same assignment) after 250 ms, 500 ms, 1 s, ... until the timeout.
  const auto deadline = Clock::now() + timeout;
  for (std::chrono::milliseconds wait{250};; wait *= 2) {
    require(impl_->controls.write(c), "worker " + id() + ": could not send the join request");
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
    try {
      if (auto rej = impl_->await(c.request_id(), server_, false, nullptr, &assignment,
                                  std::min(wait, std::max(left, std::chrono::milliseconds(1))))) {
        throw Refused("worker " + id() + ": join refused: " + rej->reason, rej->reason);
      }
      break;
    } catch (const NoAnswer&) {
      if (Clock::now() >= deadline) {
        throw NoAnswer("worker " + id() + ": no answer from " + (server_.empty() ? "the server" : server_) +
                       " to the join request " + std::to_string(c.request_id()) + " within " +
                       std::to_string(timeout.count()) + " ms");
      }
      log::info("worker", id(), ": no answer to join request ", c.request_id(), " after ", wait.count(),
                " ms; sending it again");
    }
  }
  if (server_.empty()) server_ = assignment.server().to_string();
  joined_ = true;
  // The server answered once its observation writer for us matched our reader; our side matches it about then.
  // A batch that comes before is repaired by RELIABLE, so this wait only avoids that delay.
  impl_->observations.wait_for_matched(1, std::min<std::chrono::milliseconds>(timeout, std::chrono::seconds(2)));
  return {assignment.env_ids().begin(), assignment.env_ids().end()};
}

std::vector<EnvId> WorkerClient::rejoin(std::size_t count, const std::function<bool()>& stop) {
  const std::string previous = server_;
  if (joined_) {
    try {
      goodbye();  // a server that still lives (it stopped answering, or forgot us) frees our old envs at once
    } catch (const std::exception&) {
    }
  }
  joined_ = false;
  server_.clear();
  const ServerChoice asked = choice_;
  for (std::chrono::milliseconds wait{250};; wait = std::min<std::chrono::milliseconds>(wait * 2, std::chrono::seconds(4))) {
    if (stop && stop()) throw Error("worker " + id() + ": stopped while looking for a server");
    // The previous server first when it is back with room (same name, a new participant), else the best other.
    std::vector<ServerInfo> alive = impl_->alive_servers();
    ServerChoice now = asked;
    if (asked.name.empty()) {
      for (const ServerInfo& s : alive)
        if (s.name == previous && asked.suits(s) && s.envs_free >= count) now.name = previous;
    }
    choice_ = now;
    try {
      std::vector<EnvId> envs = join(count, std::chrono::milliseconds(2000));
      if (envs.size() < count) {  // a server short of envs gives fewer; a rejoin needs them all
        const std::string partial = server_;
        goodbye();
        server_.clear();
        throw Error("server " + partial + " had only " + std::to_string(envs.size()) + " of " +
                    std::to_string(count) + " free");
      }
      choice_ = asked;
      log::info("worker", id(), ": rejoined ", server_, " (", envs.size(), " envs)",
                server_ == previous ? " - the same server" : " after " + previous);
      return envs;
    } catch (const Error& e) {
      choice_ = asked;
      log::info("worker", id(), ": no server to rejoin yet (", e.what(), "); next try in ", wait.count(), " ms");
    }
    const auto until = Clock::now() + wait;
    while (Clock::now() < until && !(stop && stop())) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
}

std::optional<Rejection> WorkerClient::reset(std::span<const EnvId> envs, const std::string& scene,
                                             std::uint64_t episode_id, msg::ObservationBatch& out,
                                             std::chrono::milliseconds timeout) {
  msg::EpisodeControl c;
  c.worker(id());
  c.request_id(next_request_id());
  c.kind(msg::CONTROL_RESET);
  c.env_ids(std::vector<std::uint32_t>(envs.begin(), envs.end()));
  c.scene(scene);
  c.episode_id(episode_id);
  c.server(server_);
  require(impl_->controls.write(c), "worker " + id() + ": could not send the reset request");
  return impl_->await(c.request_id(), server_, joined_, &out, nullptr, timeout);
}

std::optional<Rejection> WorkerClient::step(std::span<const EnvId> envs, std::span<const std::uint8_t> actions,
                                            msg::ObservationBatch& out, std::chrono::milliseconds timeout,
                                            bool want_supervision) {
  msg::StepRequest r;
  r.worker(id());
  r.request_id(next_request_id());
  r.seq(++last_seq_);
  r.env_ids(std::vector<std::uint32_t>(envs.begin(), envs.end()));
  r.actions(std::vector<std::uint8_t>(actions.begin(), actions.end()));
  r.want_supervision(want_supervision);
  r.server(server_);
  return send_step(r, out, timeout);
}

std::optional<Rejection> WorkerClient::send_step(const msg::StepRequest& request, msg::ObservationBatch& out,
                                                 std::chrono::milliseconds timeout) {
  impl_->timing = StepTiming{};
  impl_->timing.request_write_s = dds::wall_clock_s();
  require(impl_->requests.write(request),
          "worker " + id() + ": step request " + std::to_string(request.request_id()) + " could not be sent");
  impl_->timing.request_sent_s = dds::wall_clock_s();
  return impl_->await(request.request_id(), server_, joined_, &out, nullptr, timeout);
}

const StepTiming& WorkerClient::last_step_timing() const { return impl_->timing; }

std::optional<ServerInfo> WorkerClient::status(std::chrono::milliseconds timeout) {
  const auto deadline = Clock::now() + timeout;
  std::uint64_t seen = impl_->wakeup.count();
  for (;;) {
    const std::vector<ServerInfo> alive = impl_->alive_servers();
    const ServerInfo* best = nullptr;
    for (const ServerInfo& s : alive) {
      if (!server_.empty()) {
        if (s.name == server_) best = &s;
      } else if (choice_.suits(s) && (best == nullptr || s.envs_free > best->envs_free)) {
        best = &s;
      }
    }
    if (best != nullptr) return *best;
    if (Clock::now() >= deadline) return std::nullopt;
    seen = impl_->wakeup.wait_for(seen, std::chrono::milliseconds(50));
  }
}

void WorkerClient::release(std::span<const EnvId> envs) {
  msg::EpisodeControl c;
  c.worker(id());
  c.request_id(next_request_id());
  c.kind(msg::CONTROL_RELEASE);
  c.env_ids(std::vector<std::uint32_t>(envs.begin(), envs.end()));
  c.server(server_);
  require(impl_->controls.write(c), "worker " + id() + ": could not send the release request");
}

void WorkerClient::goodbye() {
  msg::EpisodeControl c;
  c.worker(id());
  c.request_id(next_request_id());
  c.kind(msg::CONTROL_GOODBYE);
  c.server(server_);
  joined_ = false;
  require(impl_->controls.write(c), "worker " + id() + ": could not send goodbye");
  // Give the reliable writer a moment to deliver it before the participant goes away (not a lost server's).
  if (!impl_->lost.load())
    impl_->controls.get()->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(0, 500'000'000));
}

}  // namespace ans::service
