// Placement under failover as a property (issue 30; domains 214 and 215: ctest runs the two sequences at once).
// Three `ans server`s of 5 envs (real processes, killed with SIGKILL or stopped with SIGTERM, and started again
// under their name) and eight clients of 1-3 envs (WorkerClients in this process, one thread each: place, reset,
// step until the server is lost, rejoin). After each
// random event (a server killed / stopped / restarted, a client leaving / joining) the cluster must settle within
// the bound, and settled means:
//  - no leak and no double grant: every live server's envs_assigned and workers are those of the clients placed
//    on it, and no client is placed on a server that is gone;
//  - nobody who fits waits: no waiting client's envs fit in the free envs of a live server.
// ANS_PLACEMENT_SEED picks another sequence; ANS_PLACEMENT_EVENTS another length.
#include <gtest/gtest.h>
#include <signal.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "common/error.h"
#include "idl/step.h"
#include "server/service/worker_client.h"
#include "tests/eval/processes.h"

namespace ans::service {
namespace {
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;
namespace fs = std::filesystem;

constexpr std::size_t kServers = 3, kClients = 8, kEnvsPerServer = 5;
// The bound for a loaded 2-core machine, from the event (a kill's 1.5 s lease included).
constexpr auto kSettleBound = 10s;

// One client: its own participant and thread. What it holds is published for the checker under `m`.
struct Client {
  std::size_t index = 0, count = 1;
  std::unique_ptr<WorkerClient> wc;
  std::thread thread;
  std::atomic<bool> stop{false};
  std::mutex m;
  bool placed = false;
  std::string server;
  std::string error;  // an unexpected exception or rejection: the test fails on it

  void set(bool is_placed, const std::string& name) {
    std::lock_guard lock(m);
    placed = is_placed;
    server = name;
  }
  void fail(const std::string& what) {
    std::lock_guard lock(m);
    if (error.empty()) error = what;
  }

  void run() {
    auto stopped = [this] { return stop.load(); };
    msg::ObservationBatch batch;
    try {
      std::vector<EnvId> envs = wc->place(count, stopped);
      set(true, wc->server());
      bool fresh = true;
      while (!stop.load()) {
        try {
          if (fresh) {  // a new place: start an episode on each env
            for (EnvId e : envs) {
              if (auto rej = wc->reset(std::span<const EnvId>(&e, 1), "", 0, batch, 5s))
                fail("client " + std::to_string(index) + ": reset refused: " + rej->reason);
            }
            fresh = false;
          }
          const std::vector<std::uint8_t> turn(envs.size(), 1);
          if (auto rej = wc->step(envs, turn, batch, 5s)) fail("client " + std::to_string(index) + ": " + rej->reason);
          bool done = false;
          for (const auto& o : batch.envs()) done = done || o.done();
          fresh = done;
          std::this_thread::sleep_for(20ms);  // light load: 8 clients on 2 cores beside 3 servers
        } catch (const ServerLost&) {
          set(false, "");
          envs = wc->rejoin(count, stopped);
          set(true, wc->server());
          fresh = true;
        }
      }
    } catch (const Error& e) {
      if (!stop.load()) fail("client " + std::to_string(index) + ": " + e.what());
    }
    set(false, "");
  }
};

class Cluster {
 public:
  Cluster(int domain, std::uint64_t seed, const fs::path& split) : domain_(domain), split_(split), rng_(seed) {
    dds::DdsConfig c;
    c.domain_id = domain_;
    observer_ = std::make_unique<WorkerClient>(c);
    std::uniform_int_distribution<std::size_t> envs(1, 3);
    for (std::size_t k = 0; k < kClients; ++k) {
      clients_.push_back(std::make_unique<Client>());
      clients_.back()->index = k;
      clients_.back()->count = envs(rng_);
    }
    servers_.resize(kServers);
  }
  ~Cluster() {
    for (auto& c : clients_) leave(*c);
    for (auto& s : servers_) s.reset();
  }

  std::mt19937_64& rng() { return rng_; }
  bool server_live(std::size_t k) const { return servers_[k] != nullptr; }
  bool client_running(std::size_t k) const { return clients_[k]->wc != nullptr; }
  std::size_t count(std::size_t k) const { return clients_[k]->count; }

  void start_server(std::size_t k) {
    servers_[k] = std::make_unique<test::ChildProcess>(std::vector<std::string>{
        "/bin/sh", "-c",
        "exec " + std::string(ANS_BIN) + " --log-level warn server --scenes " + split_.string() + " --envs " +
            std::to_string(kEnvsPerServer) + " --max-steps 100 --threads 1 --name " + name(k) + " --domain " +
            std::to_string(domain_)});
    ASSERT_NE(test::line_starting(*servers_[k], "server "), "") << name(k) << " did not start";
  }
  void kill_server(std::size_t k, int sig) {
    servers_[k]->stop(sig);
    servers_[k].reset();
  }
  void join(std::size_t k) {
    Client& c = *clients_[k];
    dds::DdsConfig d;
    d.domain_id = domain_;
    c.wc = std::make_unique<WorkerClient>(d);
    c.stop = false;
    c.thread = std::thread([&c] { c.run(); });
  }
  void leave(Client& c) {
    if (!c.wc) return;
    c.stop = true;
    c.thread.join();
    c.wc.reset();
  }
  void leave(std::size_t k) { leave(*clients_[k]); }

  // "" when settled, else what is not yet so.
  std::string unsettled() {
    std::map<std::string, ServerInfo> seen;
    for (const ServerInfo& s : observer_->servers()) seen[s.name] = s;
    std::map<std::string, std::size_t> envs, workers;
    std::vector<std::pair<std::size_t, std::size_t>> waiting;  // (client, count)
    for (auto& c : clients_) {
      if (!c->wc) continue;
      std::lock_guard lock(c->m);
      if (!c->error.empty()) return "error: " + c->error;
      if (c->placed) {
        envs[c->server] += c->count;
        workers[c->server] += 1;
      } else {
        waiting.emplace_back(c->index, c->count);
      }
    }
    for (std::size_t k = 0; k < kServers; ++k) {
      const auto it = seen.find(name(k));
      if (!server_live(k)) {
        if (it != seen.end()) return name(k) + " is gone but still seen";
        if (envs.count(name(k)) > 0) return "a client is placed on " + name(k) + ", which is gone";
        continue;
      }
      if (it == seen.end()) return name(k) + " is live but not seen";
      const ServerInfo& s = it->second;
      if (s.envs_assigned != envs[name(k)] || s.workers != workers[name(k)]) {
        return name(k) + " has " + std::to_string(s.envs_assigned) + " envs of " + std::to_string(s.workers) +
               " workers assigned, its clients hold " + std::to_string(envs[name(k)]) + " of " +
               std::to_string(workers[name(k)]);
      }
      for (const auto& [client, want] : waiting) {
        if (s.envs_total - s.envs_assigned >= want) {
          return "client " + std::to_string(client) + " waits for " + std::to_string(want) + " envs while " + name(k) +
                 " has " + std::to_string(s.envs_total - s.envs_assigned) + " free";
        }
      }
    }
    return "";
  }

  // Waits until settled; returns the seconds it took, or fails with the last reason after the bound.
  double settle(const std::string& event) {
    const auto t0 = Clock::now();
    std::string why;
    while (Clock::now() - t0 < kSettleBound * 3) {
      why = unsettled();
      if (why.empty()) break;
      std::this_thread::sleep_for(50ms);
    }
    const double s = std::chrono::duration<double>(Clock::now() - t0).count();
    EXPECT_EQ(why, "") << "not settled " << s << " s after " << event;
    EXPECT_LE(s, std::chrono::duration<double>(kSettleBound).count()) << event << ": settled only after " << s << " s";
    return s;
  }

  std::string describe() {
    std::string out;
    for (const ServerInfo& s : observer_->servers())
      out += s.name + " " + std::to_string(s.envs_assigned) + "/" + std::to_string(s.envs_total) + " ";
    return out;
  }

  static std::string name(std::size_t k) {
    static const char* const kNames[kServers] = {"s1", "s2", "s3"};
    return kNames[k];
  }

 private:
  int domain_;
  fs::path split_;
  std::mt19937_64 rng_;
  std::unique_ptr<WorkerClient> observer_;
  std::vector<std::unique_ptr<test::ChildProcess>> servers_;
  std::vector<std::unique_ptr<Client>> clients_;
};

std::uint64_t env_or(const char* name, std::uint64_t fallback) {
  const char* v = std::getenv(name);
  return v != nullptr ? std::strtoull(v, nullptr, 10) : fallback;
}

void run_sequence(int domain, std::uint64_t seed) {
  seed = env_or("ANS_PLACEMENT_SEED", seed);
  const std::size_t events = env_or("ANS_PLACEMENT_EVENTS", 12);
  test::TempDir tmp("ans-placement-" + std::to_string(seed));
  const fs::path split = test::make_split(ANS_BIN, tmp.path, 1);
  ASSERT_FALSE(split.empty());
  Cluster cluster(domain, seed, split);
  std::vector<double> times;
  for (std::size_t k = 0; k < kServers; ++k) cluster.start_server(k);
  std::string sizes;
  for (std::size_t k = 0; k < kClients; ++k) sizes += std::to_string(cluster.count(k)) + " ";
  std::printf("seed %llu: clients of %senvs\n", static_cast<unsigned long long>(seed), sizes.c_str());
  // The clients join in a random order.
  std::vector<std::size_t> order(kClients);
  for (std::size_t k = 0; k < kClients; ++k) order[k] = k;
  std::shuffle(order.begin(), order.end(), cluster.rng());
  for (std::size_t k : order) {
    cluster.join(k);
    times.push_back(cluster.settle("client " + std::to_string(k) + " joined"));
    if (::testing::Test::HasFailure()) return;
  }
  for (std::size_t e = 0; e < events; ++e) {
    std::vector<std::pair<std::string, std::function<void()>>> options;
    for (std::size_t k = 0; k < kServers; ++k) {
      if (cluster.server_live(k)) {
        options.emplace_back("kill -9 " + Cluster::name(k), [&, k] { cluster.kill_server(k, SIGKILL); });
        options.emplace_back("SIGTERM " + Cluster::name(k), [&, k] { cluster.kill_server(k, SIGTERM); });
      } else {
        options.emplace_back("restart " + Cluster::name(k), [&, k] { cluster.start_server(k); });
        options.emplace_back("restart " + Cluster::name(k), [&, k] { cluster.start_server(k); });
      }
    }
    for (std::size_t k = 0; k < kClients; ++k) {
      if (cluster.client_running(k))
        options.emplace_back("client " + std::to_string(k) + " leaves", [&, k] { cluster.leave(k); });
      else
        options.emplace_back("client " + std::to_string(k) + " joins", [&, k] { cluster.join(k); });
    }
    std::uniform_int_distribution<std::size_t> pick(0, options.size() - 1);
    const auto& [what, act] = options[pick(cluster.rng())];
    act();
    const double s = cluster.settle(what);
    times.push_back(s);
    std::printf("event %2zu %-18s settled %.2f s: %s\n", e, what.c_str(), s, cluster.describe().c_str());
    if (::testing::Test::HasFailure()) return;
  }
  std::sort(times.begin(), times.end());
  std::printf("settled after %zu events: median %.2f s, max %.2f s\n", times.size(), times[times.size() / 2],
              times.back());
}

TEST(Placement, RandomKillsRestartsAndJoinsAlwaysSettle) { run_sequence(215, 1); }
TEST(Placement, AnotherSequenceAlwaysSettles) { run_sequence(214, 2); }

}  // namespace
}  // namespace ans::service
