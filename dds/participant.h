#pragma once
// One DDS domain participant with ans transports, discovery, security and QoS profiles. RAII: the destructor
// deletes every entity it created (endpoints, topics, publisher, subscriber, then the participant), which also
// removes this process's /dev/shm segments. Fast DDS types are forward-declared: include dds/endpoint.h (heavy)
// only where readers/writers are made.
#include <memory>
#include <string>

#include "dds/config.h"

namespace eprosima::fastdds::dds {
class DomainParticipant;
class Publisher;
class Subscriber;
class Topic;
class TopicDataType;
class TopicDescription;
}  // namespace eprosima::fastdds::dds

namespace ans::dds {

class Participant {
 public:
  explicit Participant(const DdsConfig& config);  // throws ans::Error (bad config, creation failed)
  ~Participant();
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;

  eprosima::fastdds::dds::DomainParticipant* get() const;
  eprosima::fastdds::dds::Publisher* publisher() const;
  eprosima::fastdds::dds::Subscriber* subscriber() const;

  // The topic `name`, created on first use; registers `type` (taking ownership) if it is not yet registered.
  eprosima::fastdds::dds::Topic* topic(const std::string& name, eprosima::fastdds::dds::TopicDataType* type);

  // `name` restricted to samples addressed to `worker` (a ContentFilteredTopic with the ANS_WORKER filter, see
  // dds/worker_filter.h); for readers of ObservationBatch, ErrorReply and EpisodeControl.
  eprosima::fastdds::dds::TopicDescription* topic_for_worker(const std::string& name,
                                                             eprosima::fastdds::dds::TopicDataType* type,
                                                             const std::string& worker);

  // This participant's GUID prefix, 24 hex digits: the worker id peers see in SampleInfo.
  const std::string& guid_prefix() const;
  const DdsConfig& config() const;

  // Endpoints (dds/endpoint.h) register here so that the destructor can assert none outlives the participant.
  void endpoint_created();
  void endpoint_deleted();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};


}  // namespace ans::dds
