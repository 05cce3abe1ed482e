#pragma once
// Building DomainParticipantQos from DdsConfig. Internal to dds/ (includes Fast DDS headers).
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>

#include "dds/config.h"

namespace ans::dds::detail {

// Transports (SHM with a large segment + UDPv4, builtin transports off), security properties and, when
// config.discovery_server is set, the discovery-server CLIENT settings. Starts from the ans_participant profile.
eprosima::fastdds::dds::DomainParticipantQos participant_qos(const DdsConfig& config);

// The GUID prefix every ans discovery server uses (Fast DDS's default for server id 0, so `fastdds discovery -i 0`
// is interchangeable with `ans discovery`).
const char* discovery_server_guid_prefix();

void add_transports(eprosima::fastdds::dds::DomainParticipantQos& qos, const TransportConfig& transport);

}  // namespace ans::dds::detail
