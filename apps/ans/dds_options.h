#pragma once
// The DDS options every networked subcommand shares (server, agent, eval, bench dds): domain, discovery server,
// security. Header-only, included by the cmd_*.cpp that need it.
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "dds/config.h"

namespace ans::cli {

struct DdsOptions {
  int domain = 0;
  std::string discovery_server;  // HOST:PORT
  std::string security_dir;
  bool no_shm = false;
  std::vector<std::string> interfaces;

  void add_to(CLI::App& cmd) {
    cmd.add_option("--domain", domain, "DDS domain id (0-232); every process of one deployment uses the same")
        ->capture_default_str();
    cmd.add_option("--discovery-server", discovery_server,
                   "HOST:PORT of a discovery server (`ans discovery`), for networks without multicast");
    cmd.add_option("--security", security_dir, "DDS Security folder made by scripts/make-certs.sh");
    cmd.add_flag("--no-shm", no_shm, "UDP only: no shared memory, no data-sharing (containers without shared /dev/shm)");
    cmd.add_option("--interface", interfaces,
                   "network interface for DDS over UDP, by IPv4 address or name (repeatable; default: all); give "
                   "every process of a deployment one on the network they share");
  }
  // identity: the role folder under the security dir (server, worker, eval, trainer).
  dds::DdsConfig config(const std::string& participant_name, const std::string& identity) const {
    dds::DdsConfig c;
    c.domain_id = domain;
    c.participant_name = participant_name;
    c.discovery_server = discovery_server;
    c.security.dir = security_dir;
    if (!security_dir.empty()) c.security.identity = identity;
    c.transport.interfaces = interfaces;
    if (no_shm) {
      c.transport.shm = false;
      c.transport.data_sharing = false;
    }
    c.validate();
    return c;
  }
};

// `--transport` of the processes that host a DdsService (server, bench dds): how the server reaches workers and
// eval clients. "udp": UDP only, also on one host, except observation batches, which go to same-host workers by
// data-sharing (--no-shm turns that off too). "shm": shared memory to local peers (UDP to remote ones).
// See docs/DDS.md (Transports, Data-sharing on the per-worker observation topics) for the measurements.
struct ServerTransportOption {
  std::string kind = "udp";
  bool data_sharing = false;
  void add_to(CLI::App& cmd) {
    cmd.add_option("--transport", kind,
                   "server <-> worker transport on one host: udp|shm (shm: UDP to remote peers, and observation "
                   "batches by data-sharing to same-host workers)")
        ->check(CLI::IsMember({"udp", "shm"}))
        ->capture_default_str();
    cmd.add_flag("--data-sharing", data_sharing,
                 "udp: still send observation batches to same-host workers by data-sharing (~8% more env steps/s); "
                 "a server killed mid-write can then abort those workers (docs/DDS.md, \"Several servers\")");
  }
  bool shm() const { return kind == "shm"; }
  bool observation_sharing() const { return data_sharing || shm(); }
};

}  // namespace ans::cli
