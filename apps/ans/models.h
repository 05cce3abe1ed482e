#pragma once
// `--weights` / `--init-weights` take a folder (slam.pt, global.pt, local.pt) or the name of a shipped model
// (models/<name>/, e.g. `ans-small`), found beside the binary as the QoS profiles are (common/files.h).
#include <filesystem>
#include <string>

#include "common/error.h"
#include "common/files.h"

namespace ans::cli {

inline std::string resolve_weights(const std::string& folder_or_name) {
  namespace fs = std::filesystem;
  if (fs::is_directory(folder_or_name)) return folder_or_name;
  const bool name = !folder_or_name.empty() && folder_or_name.find('/') == std::string::npos;
  require(name, "weights '" + folder_or_name + "': no such folder");
  std::string looked;
  const fs::path found = find_beside_executable(fs::path("models") / folder_or_name, &looked);
  require(!found.empty() && fs::is_directory(found),
          "weights '" + folder_or_name + "': neither a folder nor a shipped model (looked in:" + looked + ")");
  return found.string();
}

}  // namespace ans::cli
