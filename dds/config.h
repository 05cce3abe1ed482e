#pragma once
// Configuration of one DDS participant. Plain struct, no Fast DDS headers: included by every process's CLI.
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace ans::dds {

// Fast DDS knows domains 0..232 (UDP ports 7400 + 250 * domain must fit in 16 bits).
inline constexpr int kMaxDomainId = 232;

struct TransportConfig {
  bool shm = true;                             // shared-memory transport between processes on one host
  std::uint32_t shm_segment_bytes = 16u << 20; // default 512 KB throttles 115 KB frames to ~1k msg/s
  bool udp = true;                             // UDPv4, needed across hosts and for discovery servers
  std::uint32_t udp_buffer_bytes = 4u << 20;   // socket buffers; UDP-only streaming loses samples below ~4 MB
  // Data-sharing (writer and reader map one pool in /dev/shm) where the QoS profile allows it (AUTOMATIC).
  // false: every endpoint OFF, so samples go through the transports above (hosts that only look alike, tests).
  bool data_sharing = true;
  // `--interface`: the network interfaces UDP may use (IPv4 address or interface name each; empty = all). Every
  // locator this participant announces, listens on or sends from is on them (Fast DDS's interface whitelist), for
  // user traffic and discovery alike. Names are resolved to their IPv4 address when the participant is made.
  std::vector<std::string> interfaces;
  void validate() const;                       // throws ans::Error
};

// The IPv4 addresses of `interfaces` (addresses as given; names through getifaddrs). Throws ans::Error naming an
// interface that does not exist or has no IPv4 address, and listing those that do.
std::vector<std::string> resolve_interfaces(const std::vector<std::string>& interfaces);

struct SecurityConfig {
  std::string dir;       // empty = security off; else made by scripts/make-certs.sh
  std::string identity;  // subfolder of dir holding cert.pem, key.pem, permissions.smime ("server", "worker", ...)
  bool enabled() const { return !dir.empty(); }
  void validate() const;  // throws ans::Error naming the missing file
};

struct DdsConfig {
  int domain_id = 0;
  std::string participant_name = "ans";
  std::string discovery_server;   // "HOST:PORT": discovery-server CLIENT; empty = multicast discovery
  std::string qos_profiles_file;  // empty = ans_profiles.xml found next to the binary (see qos.h)
  SecurityConfig security;
  TransportConfig transport;
  void validate() const;  // throws ans::Error
};

struct HostPort {
  std::string host;  // IPv4 address (names are resolved by parse_host_port)
  std::uint16_t port = 0;
};

// "10.0.0.1:11811" or "server.local:11811" -> {ipv4, port}. Throws ans::Error naming the text.
HostPort parse_host_port(std::string_view text);

// The participant GUID prefix of this session key format: 24 lowercase hex digits.
inline constexpr std::size_t kGuidPrefixHexChars = 24;

}  // namespace ans::dds
