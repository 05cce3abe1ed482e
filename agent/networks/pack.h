#pragma once
// Shipped models (models/NAME): a weights folder's slam.pt, global.pt and local.pt re-saved with fp16 tensors
// (half the size; loaded back as float32 by load_weights), slam_pose.json copied. Plain C++ header.
#include <filesystem>
#include <string>

namespace ans::networks {

// Throws ans::Error naming a missing or mismatched file (the networks must be of `arch`).
void pack_weights_dir(const std::string& arch, const std::filesystem::path& in, const std::filesystem::path& out);

}  // namespace ans::networks
