// WorkerClient: choosing a server (ServerChoice), joining one, rejoining after a loss.
#include <thread>

#include "server/service/worker_client_impl.h"

namespace ans::service {
using Clock = std::chrono::steady_clock;

bool ServerChoice::suits(const ServerInfo& s) const {
  if (!name.empty() && s.name != name) return false;
  if (s.draining) return false;
  for (const std::string& scene : scenes)
    if (std::find(s.scenes.begin(), s.scenes.end(), scene) == s.scenes.end()) return false;
  return true;
}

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

}  // namespace ans::service
