#include "dds/config.h"

#include <arpa/inet.h>
#include <ifaddrs.h>
#include <netdb.h>
#include <netinet/in.h>
#include <sys/stat.h>

#include <charconv>

#include "common/error.h"

namespace ans::dds {
namespace {

bool file_exists(const std::string& path) {
  struct stat st {};
  return ::stat(path.c_str(), &st) == 0 && S_ISREG(st.st_mode);
}

}  // namespace

void TransportConfig::validate() const {
  require(shm || udp, "dds transport: at least one of shm and udp must be enabled");
  if (shm) {
    require(shm_segment_bytes >= (1u << 20) && shm_segment_bytes <= (1u << 30),
            "dds transport: shm_segment_bytes " + std::to_string(shm_segment_bytes) + " is outside 1 MiB..1 GiB");
  }
  if (udp) {
    require(udp_buffer_bytes >= (64u << 10) && udp_buffer_bytes <= (256u << 20),
            "dds transport: udp_buffer_bytes " + std::to_string(udp_buffer_bytes) + " is outside 64 KiB..256 MiB");
  }
  require(interfaces.empty() || udp, "dds transport: --interface needs the udp transport");
  (void)resolve_interfaces(interfaces);
}

std::vector<std::string> resolve_interfaces(const std::vector<std::string>& interfaces) {
  std::vector<std::string> out;
  if (interfaces.empty()) return out;
  // name -> IPv4 of every interface that has one.
  std::vector<std::pair<std::string, std::string>> known;
  ifaddrs* list = nullptr;
  if (::getifaddrs(&list) == 0) {
    for (ifaddrs* i = list; i != nullptr; i = i->ifa_next) {
      if (i->ifa_addr == nullptr || i->ifa_addr->sa_family != AF_INET) continue;
      char ip[INET_ADDRSTRLEN] = {};
      ::inet_ntop(AF_INET, &reinterpret_cast<const sockaddr_in*>(i->ifa_addr)->sin_addr, ip, sizeof ip);
      known.emplace_back(i->ifa_name, ip);
    }
    ::freeifaddrs(list);
  }
  for (const std::string& want : interfaces) {
    bool found = false;
    for (const auto& [name, ip] : known) {
      if (want == name || want == ip) {
        out.push_back(ip);
        found = true;
      }
    }
    if (!found) {
      std::string have;
      for (const auto& [name, ip] : known) have += (have.empty() ? "" : ", ") + name + " " + ip;
      throw Error("dds: --interface " + want + " is no IPv4 interface of this host (it has: " + have + ")");
    }
  }
  return out;
}

void SecurityConfig::validate() const {
  if (!enabled()) return;
  require(!identity.empty(), "dds security: --security " + dir + " needs an identity (server, worker, eval, trainer)");
  for (const std::string& f : {dir + "/ca.pem", dir + "/governance.smime", dir + "/" + identity + "/cert.pem",
                               dir + "/" + identity + "/key.pem", dir + "/" + identity + "/permissions.smime"}) {
    require(file_exists(f), "dds security: missing " + f + " (make it with scripts/make-certs.sh)");
  }
}

void DdsConfig::validate() const {
  require(domain_id >= 0 && domain_id <= kMaxDomainId,
          "dds: domain id " + std::to_string(domain_id) + " is outside 0.." + std::to_string(kMaxDomainId));
  require(!participant_name.empty(), "dds: participant name is empty");
  if (!discovery_server.empty()) {
    require(transport.udp, "dds: --discovery-server " + discovery_server + " needs the udp transport");
    (void)parse_host_port(discovery_server);
  }
  if (!qos_profiles_file.empty()) {
    require(file_exists(qos_profiles_file), "dds: QoS profiles file " + qos_profiles_file + " does not exist");
  }
  security.validate();
  transport.validate();
}

HostPort parse_host_port(std::string_view text) {
  const std::string where = "dds: discovery server '" + std::string(text) + "'";
  const auto colon = text.rfind(':');
  require(colon != std::string_view::npos && colon > 0 && colon + 1 < text.size(), where + " is not HOST:PORT");
  const std::string_view host = text.substr(0, colon);
  const std::string_view port_text = text.substr(colon + 1);
  unsigned port = 0;
  const auto [end, ec] = std::from_chars(port_text.data(), port_text.data() + port_text.size(), port);
  require(ec == std::errc() && end == port_text.data() + port_text.size() && port >= 1 && port <= 65535,
          where + ": port must be 1..65535");

  HostPort out;
  out.port = static_cast<std::uint16_t>(port);
  in_addr addr {};
  const std::string host_str(host);
  if (::inet_pton(AF_INET, host_str.c_str(), &addr) == 1) {
    out.host = host_str;
    return out;
  }
  // A host name: resolve it once, to IPv4 (Fast DDS locators take addresses).
  addrinfo hints {};
  hints.ai_family = AF_INET;
  addrinfo* res = nullptr;
  require(::getaddrinfo(host_str.c_str(), nullptr, &hints, &res) == 0 && res != nullptr,
          where + ": cannot resolve host " + host_str);
  char buf[INET_ADDRSTRLEN] = {};
  ::inet_ntop(AF_INET, &reinterpret_cast<sockaddr_in*>(res->ai_addr)->sin_addr, buf, sizeof buf);
  ::freeaddrinfo(res);
  out.host = buf;
  return out;
}

}  // namespace ans::dds
