#pragma once
// Finding and loading the QoS XML profiles (dds/qos/ans_profiles.xml, copied next to the ans binary by CMake).
#include <string>

namespace ans::dds {

inline constexpr const char* kQosProfilesFileName = "ans_profiles.xml";

// Search order: `explicit_path` if non-empty; $ANS_QOS_PROFILES; the running binary's folder and up to three
// folders above it; <binary>/../share/ans. Throws ans::Error listing where it looked.
std::string find_qos_profiles_file(const std::string& explicit_path = "");

// Loads the profiles into the DomainParticipantFactory once per process (later calls with the same file are
// no-ops; a different file throws). Must run before any default QoS is read.
void load_qos_profiles(const std::string& path);

}  // namespace ans::dds
