#include "dds/qos.h"

#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <mutex>

#include <fastdds/dds/domain/DomainParticipantFactory.hpp>

#include "common/error.h"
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
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    fs::path dir = exe.parent_path();
    std::vector<fs::path> candidates;
    for (int up = 0; up <= 3 && !dir.empty(); ++up, dir = dir.parent_path()) {
      candidates.push_back(dir / kQosProfilesFileName);
      if (dir == dir.root_path()) break;
    }
    candidates.push_back(exe.parent_path() / ".." / "share" / "ans" / kQosProfilesFileName);
    for (const fs::path& c : candidates) {
      if (fs::is_regular_file(c)) return c.lexically_normal().string();
      looked.push_back(' ');
      looked.append(c.lexically_normal().string());
    }
  }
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
