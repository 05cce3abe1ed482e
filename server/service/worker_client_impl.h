#pragma once
// WorkerClient's private state (the DDS entities, the servers seen, the wait for an answer), shared by
// worker_client.cpp (the requests) and worker_placement.cpp (choosing a server, joining, rejoining). Included only
// by those two files.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <map>
#include <mutex>
#include <set>
#include <string>

#include "common/log.h"
#include "dds/endpoint.h"
#include "dds/participant.h"
#include "dds/topics.h"
#include "idl/controlPubSubTypes.h"
#include "idl/stepPubSubTypes.h"
#include "server/service/worker_client.h"

namespace ans::service {
namespace worker_detail {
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
// How long one server's answer to a join is waited for at least: a server holds a join until the newcomer's
// readers match (up to 2 s) and its priming sample is acknowledged (up to 0.5 s), then grants it anyway.
constexpr std::chrono::milliseconds kJoinAnswerWait{4000};
}  // namespace worker_detail
using worker_detail::NoAnswer;
using worker_detail::Refused;

struct WorkerClient::Impl {
  using Clock = worker_detail::Clock;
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
      if (gone.count(k.info.participant) == 0 && now - k.seen < worker_detail::kStatusStale) out.push_back(k.info);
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
        if (control_in.worker() != me) continue;
        if (const std::string from = control_in.server().to_string(); !from_server(from)) {
          // A grant from a server this worker is not asking: a join it gave up on there (no answer in time) was
          // granted after all. Its envs go back at once; a worker's envs come from one server.
          if (control_in.kind() == msg::CONTROL_ASSIGN) cancel(from);
          continue;
        }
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

  // A GOODBYE to `server_name`, which this worker is not joined to: ends whatever it holds or is granting there.
  void cancel(const std::string& server_name) {
    const std::string& me = participant.guid_prefix();
    msg::EpisodeControl c;
    c.worker(me);
    c.request_id(0);
    c.kind(msg::CONTROL_GOODBYE);
    c.server(server_name);
    if (controls.write(c)) {
      log::info("worker", me, ": gave up on a join at ", server_name, "; told it so");
    } else {
      log::warn("worker", me, ": could not cancel a join at ", server_name);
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

}  // namespace ans::service
