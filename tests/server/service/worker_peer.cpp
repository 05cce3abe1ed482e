// Helper process for the service tests: a worker that joins, prints its environments, then idles until killed
// or signalled. Usage: service_worker_peer DOMAIN COUNT
#include <cstdio>
#include <cstdlib>

#include "common/error.h"
#include "dds/shutdown.h"
#include "server/service/worker_client.h"

int main(int argc, char** argv) {
  using namespace std::chrono_literals;
  if (argc != 3) {
    std::fprintf(stderr, "usage: %s DOMAIN COUNT\n", argv[0]);
    return 2;
  }
  try {
    ans::dds::ShutdownSignal signals;
    ans::dds::DdsConfig config;
    config.domain_id = std::atoi(argv[1]);
    config.participant_name = "worker-peer";
    ans::service::WorkerClient worker(config);
    if (!worker.wait_for_server(10s)) throw ans::Error("no server");
    const auto envs = worker.join(static_cast<std::size_t>(std::atoi(argv[2])), 5s);
    std::printf("joined %zu\n", envs.size());
    std::fflush(stdout);
    while (!ans::dds::ShutdownSignal::wait_for(1000ms)) {
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "worker_peer: %s\n", e.what());
    return 1;
  }
  return 0;
}
