#pragma once
// Test helper: what a client that never joins (an observer) sees of the servers of a domain, by their statuses.
#include <chrono>
#include <functional>
#include <string>
#include <thread>

#include "server/service/worker_client.h"

namespace ans::test {

// Waits up to `timeout` until `observer` has a status of server `name` for which `ok` holds.
inline bool server_reaches(service::WorkerClient& observer, const std::string& name,
                           const std::function<bool(const service::ServerInfo&)>& ok,
                           std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    for (const service::ServerInfo& s : observer.servers())
      if (s.name == name && ok(s)) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return false;
}

}  // namespace ans::test
