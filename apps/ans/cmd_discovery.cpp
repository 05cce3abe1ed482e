// `ans discovery`: a Fast DDS discovery server for networks without multicast.
#include <cstdio>
#include <string>

#include "apps/ans/commands.h"
#include "dds/discovery_server.h"
#include "dds/shutdown.h"

namespace ans::cli {

void add_discovery_command(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "discovery", "Run a DDS discovery server; start every other process with --discovery-server HOST:PORT");
  auto config = std::make_shared<dds::DiscoveryServerConfig>();
  cmd->add_option("--port", config->port, "UDP port to listen on")->capture_default_str();
  cmd->add_option("--address", config->address, "IPv4 address to listen on (0.0.0.0 = all)")->capture_default_str();
  cmd->add_option("--domain", config->domain_id, "DDS domain id (0-232)")->capture_default_str();
  cmd->callback([config] {
    dds::ShutdownSignal signals;
    dds::DiscoveryServer server(*config);
    std::printf("discovery server on %s:%u (Ctrl-C to stop)\n", config->address.c_str(), config->port);
    std::fflush(stdout);
    while (!dds::ShutdownSignal::wait_for(std::chrono::milliseconds(1000))) {
    }
  });
}

}  // namespace ans::cli
