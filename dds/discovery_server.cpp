#include "dds/discovery_server.h"

#include <arpa/inet.h>

#include <sstream>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastrtps/utils/IPLocator.h>

#include "common/error.h"
#include "common/log.h"
#include "dds/participant_qos.h"

namespace ans::dds {
namespace fdds = eprosima::fastdds::dds;
namespace frtps = eprosima::fastrtps::rtps;

void DiscoveryServerConfig::validate() const {
  in_addr addr{};
  require(::inet_pton(AF_INET, address.c_str(), &addr) == 1,
          "discovery server: address '" + address + "' is not an IPv4 address");
  require(port != 0, "discovery server: port 0 is not allowed");
  require(domain_id >= 0 && domain_id <= kMaxDomainId,
          "discovery server: domain id " + std::to_string(domain_id) + " is outside 0.." +
              std::to_string(kMaxDomainId));
  require(transport.udp, "discovery server: the udp transport must be on (clients reach the server over UDP)");
  transport.validate();
}

DiscoveryServer::DiscoveryServer(const DiscoveryServerConfig& config) : config_(config) {
  config.validate();
  fdds::DomainParticipantQos qos = fdds::PARTICIPANT_QOS_DEFAULT;
  qos.name("ans_discovery_server");
  detail::add_transports(qos, config.transport);
  auto& builtin = qos.wire_protocol().builtin;
  builtin.discovery_config.discoveryProtocol = frtps::DiscoveryProtocol_t::SERVER;
  std::istringstream(detail::discovery_server_guid_prefix()) >> qos.wire_protocol().prefix;
  frtps::Locator_t locator;
  locator.kind = LOCATOR_KIND_UDPv4;
  frtps::IPLocator::setIPv4(locator, config.address);
  locator.port = config.port;
  builtin.metatrafficUnicastLocatorList.push_back(locator);

  participant_ = fdds::DomainParticipantFactory::get_instance()->create_participant(config.domain_id, qos);
  require(participant_ != nullptr, "discovery server: cannot listen on " + config.address + ":" +
                                       std::to_string(config.port) + " (port in use or address not local?)");
  log::info("dds", "discovery server listening on ", config.address, ":", config.port);
}

DiscoveryServer::~DiscoveryServer() {
  participant_->delete_contained_entities();
  fdds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
}

}  // namespace ans::dds
