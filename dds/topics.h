#pragma once
// Topic names and the QoS profile (dds/qos/ans_profiles.xml) each one uses. Plain constants, no Fast DDS headers.
#include <string>

namespace ans::dds::topics {

inline constexpr const char* kStepRequest = "ans_step_request";    // StepRequest, worker -> server
inline constexpr const char* kObservation = "ans_observation";     // ObservationBatch, server -> worker
inline constexpr const char* kControl = "ans_control";             // EpisodeControl, worker -> server
inline constexpr const char* kAssignment = "ans_assignment";       // EpisodeControl, server -> worker
inline constexpr const char* kError = "ans_error";                 // ErrorReply, server -> worker
inline constexpr const char* kStatus = "ans_status";               // ServerStatus, server -> anyone
inline constexpr const char* kMetrics = "ans_metrics";             // Metrics, anyone -> anyone
inline constexpr const char* kWeights = "ans_weights";             // WeightsChunk, trainer -> workers

// The server answers each joined worker on a topic of its own (ObservationBatch, profile ans_observation_*), so
// a worker's transport carries only its own batches (a content filter on one shared topic acted at the reader in
// Fast DDS 2.9: docs/DDS.md). `worker` is the worker's participant GUID prefix (24 hex digits).
inline std::string observation_for(const std::string& worker) { return std::string(kObservation) + "_" + worker; }

}  // namespace ans::dds::topics

namespace ans::dds::profiles {

inline constexpr const char* kParticipant = "ans_participant";
inline constexpr const char* kRequestWriter = "ans_request_writer";
inline constexpr const char* kRequestReader = "ans_request_reader";
inline constexpr const char* kObservationWriter = "ans_observation_writer";
inline constexpr const char* kObservationReader = "ans_observation_reader";
inline constexpr const char* kControlWriter = "ans_control_writer";
inline constexpr const char* kControlReader = "ans_control_reader";
inline constexpr const char* kErrorWriter = "ans_error_writer";
inline constexpr const char* kErrorReader = "ans_error_reader";
inline constexpr const char* kStatusWriter = "ans_status_writer";
inline constexpr const char* kStatusReader = "ans_status_reader";
inline constexpr const char* kMetricsWriter = "ans_metrics_writer";
inline constexpr const char* kMetricsReader = "ans_metrics_reader";
inline constexpr const char* kWeightsWriter = "ans_weights_writer";
inline constexpr const char* kWeightsReader = "ans_weights_reader";

}  // namespace ans::dds::profiles
