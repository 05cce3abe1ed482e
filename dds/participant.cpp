#include "dds/participant.h"

#include <atomic>
#include <cstdio>
#include <filesystem>
#include <map>
#include <mutex>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/ContentFilteredTopic.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <fastdds/rtps/attributes/ServerAttributes.h>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>

#include "common/error.h"
#include "common/log.h"
#include "dds/participant_qos.h"
#include "dds/qos.h"
#include "dds/shm_cleanup.h"
#include "dds/topics.h"
#include "dds/worker_filter.h"

namespace ans::dds {
namespace fdds = eprosima::fastdds::dds;
namespace frtps = eprosima::fastrtps::rtps;
using eprosima::fastrtps::types::ReturnCode_t;

namespace detail {

const char* discovery_server_guid_prefix() { return eprosima::fastdds::rtps::DEFAULT_ROS2_SERVER_GUIDPREFIX; }

void add_transports(fdds::DomainParticipantQos& qos, const TransportConfig& transport) {
  qos.transport().use_builtin_transports = false;
  qos.transport().user_transports.clear();
  if (transport.shm) {
    auto shm = std::make_shared<eprosima::fastdds::rtps::SharedMemTransportDescriptor>();
    shm->segment_size(transport.shm_segment_bytes);
    qos.transport().user_transports.push_back(shm);
  }
  if (transport.udp) {
    auto udp = std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>();
    udp->sendBufferSize = transport.udp_buffer_bytes;
    udp->receiveBufferSize = transport.udp_buffer_bytes;
    for (const std::string& ip : resolve_interfaces(transport.interfaces)) udp->interfaceWhiteList.push_back(ip);
    qos.transport().user_transports.push_back(udp);
    qos.transport().send_socket_buffer_size = transport.udp_buffer_bytes;
    qos.transport().listen_socket_buffer_size = transport.udp_buffer_bytes;
  }
}

fdds::DomainParticipantQos participant_qos(const DdsConfig& config) {
  auto* factory = fdds::DomainParticipantFactory::get_instance();
  fdds::DomainParticipantQos qos;
  require(factory->get_participant_qos_from_profile(profiles::kParticipant, qos) == ReturnCode_t::RETCODE_OK,
          std::string("dds: QoS profile ") + profiles::kParticipant + " is missing from the profiles file");
  qos.name(config.participant_name);
  // A user's own profiles file ($FASTRTPS_DEFAULT_PROFILES_FILE) whose default participant profile declares
  // transports (<userTransports>) decides the transports; otherwise ours from TransportConfig.
  const fdds::DomainParticipantQos user = factory->get_default_participant_qos();
  if (!user.transport().user_transports.empty()) {
    qos.transport() = user.transport();
    static std::once_flag said;
    std::call_once(said, [&] {
      log::info("dds", "transports from the default participant profile of $FASTRTPS_DEFAULT_PROFILES_FILE (",
                user.transport().user_transports.size(), " user transports); --interface and --no-shm do not apply");
    });
  } else {
    add_transports(qos, config.transport);
  }

  if (!config.discovery_server.empty()) {
    const HostPort hp = parse_host_port(config.discovery_server);
    auto& disc = qos.wire_protocol().builtin.discovery_config;
    disc.discoveryProtocol = frtps::DiscoveryProtocol_t::CLIENT;
    // 50 ms: endpoints match in ~0.23 s instead of ~0.9 s with the default 450 ms.
    disc.discoveryServer_client_syncperiod = eprosima::fastrtps::Duration_t(0, 50'000'000);
    eprosima::fastdds::rtps::RemoteServerAttributes server;
    require(server.ReadguidPrefix(discovery_server_guid_prefix()), "dds: bad discovery server GUID prefix");
    frtps::Locator_t locator;
    locator.kind = LOCATOR_KIND_UDPv4;
    frtps::IPLocator::setIPv4(locator, hp.host);
    locator.port = hp.port;
    server.metatrafficUnicastLocatorList.push_back(locator);
    disc.m_DiscoveryServers.push_back(server);
    // An explicit unicast metatraffic locator (any address, well-known port filled in by Fast DDS) keeps the
    // default multicast listener (239.255.0.1, port 7400 + 250 * domain) off: clients talk to the server only.
    frtps::Locator_t any;
    any.kind = LOCATOR_KIND_UDPv4;
    qos.wire_protocol().builtin.metatrafficUnicastLocatorList.push_back(any);
    qos.wire_protocol().builtin.metatrafficMulticastLocatorList.clear();
  }

  if (config.security.enabled()) {
    // PKI-DH and Access-Permissions take only "file://" URIs with an absolute path.
    const std::string dir = "file://" + std::filesystem::absolute(config.security.dir).lexically_normal().string() + "/";
    const std::string id = dir + config.security.identity + "/";
    auto& p = qos.properties().properties();
    p.emplace_back("dds.sec.auth.plugin", "builtin.PKI-DH");
    p.emplace_back("dds.sec.auth.builtin.PKI-DH.identity_ca", dir + "ca.pem");
    p.emplace_back("dds.sec.auth.builtin.PKI-DH.identity_certificate", id + "cert.pem");
    p.emplace_back("dds.sec.auth.builtin.PKI-DH.private_key", id + "key.pem");
    p.emplace_back("dds.sec.access.plugin", "builtin.Access-Permissions");
    p.emplace_back("dds.sec.access.builtin.Access-Permissions.permissions_ca", dir + "ca.pem");
    p.emplace_back("dds.sec.access.builtin.Access-Permissions.governance", dir + "governance.smime");
    p.emplace_back("dds.sec.access.builtin.Access-Permissions.permissions", id + "permissions.smime");
    p.emplace_back("dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC");
  }
  return qos;
}

}  // namespace detail

struct Participant::Impl {
  DdsConfig config;
  fdds::DomainParticipant* participant = nullptr;
  fdds::Publisher* publisher = nullptr;
  fdds::Subscriber* subscriber = nullptr;
  std::mutex topics_mutex;
  std::map<std::string, fdds::Topic*> topics;
  std::map<std::string, fdds::ContentFilteredTopic*> filtered;
  std::string guid_prefix;
  std::atomic<int> endpoints{0};
};

Participant::Participant(const DdsConfig& config) : impl_(std::make_unique<Impl>()) {
  config.validate();
  // What killed processes left in /dev/shm goes before this process adds its own (once per process).
  sweep_dead_shm_once();
  impl_->config = config;
  load_qos_profiles(find_qos_profiles_file(config.qos_profiles_file));
  const fdds::DomainParticipantQos qos = detail::participant_qos(config);

  auto* factory = fdds::DomainParticipantFactory::get_instance();
  impl_->participant = factory->create_participant(config.domain_id, qos);
  require(impl_->participant != nullptr,
          "dds: cannot create participant '" + config.participant_name + "' on domain " +
              std::to_string(config.domain_id) +
              (config.security.enabled() ? " (check the certificates in " + config.security.dir + ")" : ""));
  // On every participant: readers need it to filter, writers to filter on their side for remote readers.
  require(impl_->participant->register_content_filter_factory(detail::kWorkerFilterClass,
                                                              &detail::WorkerFilterFactory::instance()) ==
              ReturnCode_t::RETCODE_OK,
          "dds: cannot register the worker content filter");
  impl_->publisher = impl_->participant->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
  impl_->subscriber = impl_->participant->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
  if (impl_->publisher == nullptr || impl_->subscriber == nullptr) {
    impl_->participant->delete_contained_entities();
    factory->delete_participant(impl_->participant);
    throw Error("dds: cannot create publisher/subscriber on domain " + std::to_string(config.domain_id));
  }
  const auto& prefix = impl_->participant->guid().guidPrefix;
  char hex[2 * frtps::GuidPrefix_t::size + 1] = {};
  for (unsigned i = 0; i < frtps::GuidPrefix_t::size; ++i) {
    std::snprintf(hex + 2 * i, 3, "%02x", static_cast<unsigned>(prefix.value[i]));
  }
  impl_->guid_prefix = hex;
  log::debug("dds", "participant ", config.participant_name, " ", impl_->guid_prefix, " on domain ",
             config.domain_id, config.discovery_server.empty() ? "" : " via " + config.discovery_server,
             config.security.enabled() ? " (secure)" : "");
}

Participant::~Participant() {
  if (impl_->endpoints.load() != 0) {
    log::error("dds", impl_->endpoints.load(), " endpoint(s) outlive participant ", impl_->guid_prefix);
  }
  // Contained entities first (readers, writers, publisher, subscriber, topics), then the participant.
  impl_->participant->delete_contained_entities();
  impl_->participant->unregister_content_filter_factory(detail::kWorkerFilterClass);
  fdds::DomainParticipantFactory::get_instance()->delete_participant(impl_->participant);
}

fdds::DomainParticipant* Participant::get() const { return impl_->participant; }
fdds::Publisher* Participant::publisher() const { return impl_->publisher; }
fdds::Subscriber* Participant::subscriber() const { return impl_->subscriber; }
const std::string& Participant::guid_prefix() const { return impl_->guid_prefix; }
const DdsConfig& Participant::config() const { return impl_->config; }
void Participant::endpoint_created() { ++impl_->endpoints; }
void Participant::endpoint_deleted() { --impl_->endpoints; }

fdds::Topic* Participant::topic(const std::string& name, fdds::TopicDataType* type) {
  fdds::TypeSupport support(type);  // owns `type` from here on
  std::lock_guard lock(impl_->topics_mutex);
  if (auto it = impl_->topics.find(name); it != impl_->topics.end()) return it->second;
  const std::string type_name = support.get_type_name();
  if (impl_->participant->find_type(type_name).empty()) {
    require(support.register_type(impl_->participant) == ReturnCode_t::RETCODE_OK,
            "dds: cannot register type " + type_name);
  }
  fdds::Topic* t = impl_->participant->create_topic(name, type_name, fdds::TOPIC_QOS_DEFAULT);
  require(t != nullptr, "dds: cannot create topic " + name + " (type " + type_name + ")");
  impl_->topics.emplace(name, t);
  return t;
}

}  // namespace ans::dds

namespace ans::dds {

fdds::TopicDescription* Participant::topic_for_worker(const std::string& name, fdds::TopicDataType* type,
                                                      const std::string& worker) {
  fdds::Topic* base = topic(name, type);
  const std::string cft_name = name + "/" + worker;
  std::lock_guard lock(impl_->topics_mutex);
  if (auto it = impl_->filtered.find(cft_name); it != impl_->filtered.end()) return it->second;
  fdds::ContentFilteredTopic* t =
      impl_->participant->create_contentfilteredtopic(cft_name, base, worker, {}, detail::kWorkerFilterClass);
  require(t != nullptr, "dds: cannot create the content-filtered topic " + cft_name);
  impl_->filtered.emplace(cft_name, t);
  return t;
}

}  // namespace ans::dds
