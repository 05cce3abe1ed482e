#pragma once
// A Fast DDS discovery server run in-process (`ans discovery`): participants started with
// --discovery-server HOST:PORT find each other through it, with no multicast. Same GUID prefix as
// `fastdds discovery -i 0`, so either can serve the same clients.
#include <cstdint>
#include <memory>
#include <string>

#include "dds/config.h"

namespace eprosima::fastdds::dds {
class DomainParticipant;
}

namespace ans::dds {

struct DiscoveryServerConfig {
  std::string address = "0.0.0.0";  // IPv4 to listen on; 0.0.0.0 = every interface
  std::uint16_t port = 11811;        // Fast DDS's default discovery-server port
  int domain_id = 0;
  TransportConfig transport;         // udp must stay on; shm serves clients on the same host faster
  void validate() const;             // throws ans::Error
};

class DiscoveryServer {
 public:
  explicit DiscoveryServer(const DiscoveryServerConfig& config);  // throws ans::Error (port in use, bad address)
  ~DiscoveryServer();
  DiscoveryServer(const DiscoveryServer&) = delete;
  DiscoveryServer& operator=(const DiscoveryServer&) = delete;

  const DiscoveryServerConfig& config() const { return config_; }

 private:
  DiscoveryServerConfig config_;
  eprosima::fastdds::dds::DomainParticipant* participant_ = nullptr;
};

}  // namespace ans::dds
