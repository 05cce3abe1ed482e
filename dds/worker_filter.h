#pragma once
// A content filter on the worker a message is addressed to (the first member, `string<32> worker`, of
// ObservationBatch, ErrorReply and EpisodeControl). A worker's readers use it through a ContentFilteredTopic so
// that they get only their own samples; the writer evaluates it per reader (writer-side filtering) where the
// transport allows, so other workers' batches are not even sent. It reads the key from the serialized CDR,
// without deserialising the (up to 1.8 MB) batch. Internal to dds/ (Fast DDS headers).
#include <cstdint>
#include <string>

#include <fastdds/dds/topic/IContentFilter.hpp>
#include <fastdds/dds/topic/IContentFilterFactory.hpp>

namespace ans::dds::detail {

inline constexpr const char* kWorkerFilterClass = "ANS_WORKER";

// Samples this process's worker filters turned away (addressed to someone else, or malformed), over all readers
// and writers. Where the writer filters, a worker's reader never sees another worker's batch, so in a worker
// process this stays 0 (tests/dds/worker_filter_test.cpp counts it).
std::uint64_t filtered_out_count();

// True when the payload's leading CDR string equals `worker`. Malformed payloads do not pass.
bool payload_addressed_to(const eprosima::fastrtps::rtps::SerializedPayload_t& payload, const std::string& worker);

class WorkerFilterFactory : public eprosima::fastdds::dds::IContentFilterFactory {
 public:
  // The filter expression is the worker id itself (no parameters).
  ReturnCode_t create_content_filter(const char* filter_class_name, const char* type_name,
                                     const eprosima::fastdds::dds::TopicDataType* data_type,
                                     const char* filter_expression, const ParameterSeq& filter_parameters,
                                     eprosima::fastdds::dds::IContentFilter*& filter_instance) override;
  ReturnCode_t delete_content_filter(const char* filter_class_name,
                                     eprosima::fastdds::dds::IContentFilter* filter_instance) override;
  static WorkerFilterFactory& instance();  // one per process, registered on every Participant
};

}  // namespace ans::dds::detail
