#include "dds/qos.h"

#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <mutex>

#include <fastdds/dds/domain/DomainParticipantFactory.hpp>

#include "common/error.h"
#include "common/files.h"
#include "common/log.h"

namespace ans::dds {
namespace fs = std::filesystem;

std::string find_qos_profiles_file(const std::string& explicit_path) {
  if (!explicit_path.empty()) {
    require(fs::is_regular_file(explicit_path), "dds: QoS profiles file " + explicit_path + " does not exist");
    return explicit_path;
  }
  std::string looked;
  if (const char* env = std::getenv("ANS_QOS_PROFILES"); env != nullptr && *env != '\0') {
    require(fs::is_regular_file(env), std::string("dds: $ANS_QOS_PROFILES=") + env + " does not exist");
    return env;
  }
  const fs::path found = find_beside_executable(kQosProfilesFileName, &looked);
  if (!found.empty() && fs::is_regular_file(found)) return found.string();
  throw Error(std::string("dds: cannot find ") + kQosProfilesFileName + " (looked in:" + looked +
              "); set $ANS_QOS_PROFILES");
}

void load_qos_profiles(const std::string& path) {
  static std::mutex mutex;
  static std::string loaded;
  std::lock_guard lock(mutex);
  if (!loaded.empty()) {
    require(loaded == path, "dds: QoS profiles already loaded from " + loaded + ", cannot switch to " + path);
    return;
  }
  using eprosima::fastdds::dds::DomainParticipantFactory;
  auto* factory = DomainParticipantFactory::get_instance();
  // load_profiles() first: it reads FASTRTPS_DEFAULT_PROFILES_FILE if the user set one; ours come on top.
  factory->load_profiles();
  require(factory->load_XML_profiles_file(path) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK,
          "dds: cannot parse QoS profiles file " + path);
  loaded = path;
  log::debug("dds", "loaded QoS profiles ", path);
}

}  // namespace ans::dds
