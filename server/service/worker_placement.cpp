// WorkerClient: choosing a server (ServerChoice), joining one, rejoining after a loss.
#include <thread>

#include "server/service/worker_client_impl.h"

namespace ans::service {
using Clock = std::chrono::steady_clock;
using worker_detail::kJoinAnswerWait;
// place(): the longest wait between two tries when no status shows room (a status that does ends it at once).
constexpr std::chrono::seconds kPlaceRetryMax{2};

bool ServerChoice::suits(const ServerInfo& s) const {
  if (!name.empty() && s.name != name) return false;
  if (s.draining) return false;
  for (const std::string& scene : scenes)
    if (std::find(s.scenes.begin(), s.scenes.end(), scene) == s.scenes.end()) return false;
  return true;
}

// Those with enough free envs first, most free first; `preferred` (the previous server) before any other with room.
namespace {
void order_candidates(std::vector<ServerInfo>& candidates, std::size_t count, const std::string& preferred) {
  std::stable_sort(candidates.begin(), candidates.end(), [&](const ServerInfo& a, const ServerInfo& b) {
    const bool fa = a.envs_free >= count, fb = b.envs_free >= count;
    if (fa != fb) return fa;
    const bool pa = fa && a.name == preferred, pb = fb && b.name == preferred;
    if (pa != pb) return pa;
    return a.envs_free > b.envs_free;
  });
}

// "s1 1 of 5 free, s2 0 of 5 free (draining)": what a worker that found no room says.
std::string describe_servers(const std::vector<ServerInfo>& servers) {
  std::string out;
  for (const ServerInfo& s : servers) {
    out += (out.empty() ? "" : ", ") + s.name + " " + std::to_string(s.envs_free) + " of " +
           std::to_string(s.envs_total) + " free" + (s.draining ? " (draining)" : "");
  }
  return out.empty() ? "no server seen" : out;
}
}  // namespace

std::optional<std::vector<EnvId>> WorkerClient::ask_servers(const std::vector<ServerInfo>& candidates,
                                                            std::size_t count, std::size_t min_count,
                                                            std::uint64_t request_id, Clock::time_point deadline,
                                                            std::chrono::milliseconds at_least, std::string& reasons) {
  for (const ServerInfo& s : candidates) {
    server_ = s.name;
    impl_->watch(s.participant);
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
    try {
      return send_join(request_id, count, std::max(left, at_least), min_count);
    } catch (const Refused& e) {
      reasons += std::string(reasons.empty() ? "" : "; ") + s.name + ": " + e.reason;
    } catch (const NoAnswer&) {
      reasons += std::string(reasons.empty() ? "" : "; ") + s.name + ": no answer";
      // It may still grant this join after we moved on: cancel it there (a grant already on its way is given
      // back when it arrives, Impl::await), so no server keeps envs for a worker that is elsewhere.
      impl_->cancel(s.name);
    }
  }
  server_.clear();
  return std::nullopt;
}

std::vector<EnvId> WorkerClient::join(std::size_t count, std::chrono::milliseconds timeout, std::size_t min_count) {
  if (joined_) return send_join(next_request_id(), count, timeout, min_count);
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
      if ((first_seen && (all_in || now - *first_seen > std::chrono::milliseconds(1000))) || now >= deadline) break;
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
    order_candidates(candidates, count, "");
    reasons.clear();
    if (auto envs = ask_servers(candidates, count, min_count, request_id, deadline, kJoinAnswerWait, reasons))
      return *envs;
    // Every server known now refused: another one's status may still be on its way, or envs come free. Again
    // until the deadline.
    if (Clock::now() + backoff >= deadline) {
      throw Error("worker " + id() + ": no server gave " + std::to_string(count) + " environments (" + reasons +
                  "; now " + describe_servers(candidates) + ")");
    }
    std::this_thread::sleep_for(backoff);
  }
}

std::vector<EnvId> WorkerClient::place(std::size_t count, const std::function<bool()>& stop,
                                       const std::string& previous) {
  require(!joined_, "worker " + id() + ": place() while joined to " + server_);
  const auto t0 = Clock::now();
  const auto fits = [count](const ServerInfo& s) { return s.envs_free >= count; };  // by its status
  bool said = false;
  std::size_t rounds_without_room = 0;
  for (std::chrono::milliseconds wait{250};; wait = std::min<std::chrono::milliseconds>(wait * 2, kPlaceRetryMax)) {
    if (stop && stop()) throw Error("worker " + id() + ": stopped while looking for a server");
    std::vector<ServerInfo> suitable, roomy;
    for (const ServerInfo& s : impl_->alive_servers()) {
      if (!choice_.suits(s)) continue;
      suitable.push_back(s);
      if (fits(s)) roomy.push_back(s);
    }
    // Only servers whose status shows room (a refusal is certain elsewhere); now and then all of them, in case a
    // status is late.
    std::vector<ServerInfo> ask = roomy;
    if (ask.empty() && ++rounds_without_room % 8 == 0) ask = suitable;
    order_candidates(ask, count, previous);
    std::string reasons;
    if (!ask.empty()) {
      // All or nothing (min_count = count): part of the envs is no place for this worker, and taking them from
      // another that fits would only move the problem.
      if (auto envs = ask_servers(ask, count, count, next_request_id(), Clock::now(), kJoinAnswerWait, reasons)) {
        const double waited = std::chrono::duration<double>(Clock::now() - t0).count();
        log::info("worker", id(), ": placed on ", server_, " (", envs->size(), " envs",
                  previous.empty() ? "" : server_ == previous ? ", the same server" : ", after " + previous,
                  said ? ", after waiting " + std::to_string(waited).substr(0, 5) + " s" : "", ")");
        return *envs;
      }
    }
    // Said once (then at info): the servers asked and their free envs. It goes on trying until stopped.
    const std::string line = "no server has room for " + std::to_string(count) + " environment" +
                             (count == 1 ? "" : "s") + " now (" + describe_servers(suitable) + ")" +
                             (reasons.empty() ? "" : "; asked: " + reasons) + "; waiting for one";
    // Not before the servers had time to say who they are (statuses arrive once matched).
    if (!said && (!suitable.empty() || Clock::now() - t0 > std::chrono::seconds(2))) {
      log::warn("worker", id(), ": ", line);
      said = true;
    } else {
      log::info("worker", id(), ": ", line);
    }
    // Until a status shows room (servers publish within ~50 ms of a change of their free envs), or `wait`. After a
    // refusal, first long enough for the refusing server's next status: the one that showed room was stale.
    if (!reasons.empty()) std::this_thread::sleep_for(std::chrono::milliseconds(100));
    const auto until = Clock::now() + wait;
    std::uint64_t seen = impl_->wakeup.count();
    while (Clock::now() < until && !(stop && stop())) {
      seen = impl_->wakeup.wait_for(seen, std::chrono::milliseconds(50));
      bool room = false;
      for (const ServerInfo& s : impl_->alive_servers()) room = room || (choice_.suits(s) && fits(s));
      if (room) break;
    }
  }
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
  std::vector<EnvId> envs = place(count, stop, previous);
  log::info("worker", id(), ": rejoined ", server_, " (", envs.size(), " envs)",
            server_ == previous ? " - the same server" : " after " + previous);
  return envs;
}

}  // namespace ans::service
