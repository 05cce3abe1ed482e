#include "agent/networks/arch.h"

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "common/error.h"
#include "common/files.h"

namespace ans::networks {
namespace {

void check_trunk(const ResNetArch& t, const std::string& what) {
  require(t.width > 0, what + ".width must be positive");
  for (int b : t.blocks) require(b >= 1, what + ".blocks must all be >= 1");
}

// Output side of the pose estimator's three convolutions (k4 s2, k4 s2, k3 s1, no padding).
int pose_conv_side(int V) {
  const int a = (V - 4) / 2 + 1;
  const int b = (a - 4) / 2 + 1;
  return b - 2;
}

}  // namespace

void Arch::validate() const {
  const std::string p = "arch '" + name + "': ";
  require(frame_size >= 32 && frame_size % 32 == 0, p + "frame_size must be a multiple of 32 (>= 32)");
  require(vision_range >= 24 && vision_range % 8 == 0, p + "vision_range must be a multiple of 8 (>= 24)");
  require(cell_m > 0, p + "cell_m must be positive");
  require(pose_conv_side(vision_range) >= 1, p + "vision_range too small for the pose estimator");
  check_trunk(mapper.trunk, p + "mapper.trunk");
  check_trunk(local.trunk, p + "local.trunk");
  require(mapper.reduce_channels > 0 && mapper.hidden > 0, p + "mapper sizes must be positive");
  require(mapper.dropout >= 0 && mapper.dropout < 1, p + "mapper.dropout must be in [0, 1)");
  for (int c : pose.channels) require(c > 0, p + "pose.channels must be positive");
  require(pose.hidden > 0 && pose.head_hidden > 0, p + "pose sizes must be positive");
  require(pose.dropout >= 0 && pose.dropout < 1, p + "pose.dropout must be in [0, 1)");
  require(global.G >= 16, p + "global.G must be >= 16 (four 2x poolings)");
  for (int c : global.channels) require(c > 0, p + "global.channels must be positive");
  require(global.hidden > 0 && global.hidden2 > 0, p + "global sizes must be positive");
  require(global.orientation_bins > 0 && global.orientation_dim > 0, p + "global orientation embedding sizes");
  require(local.reduce_channels > 0, p + "local.reduce_channels must be positive");
  require(local.angle_bins > 0 && local.distance_bins > 0 && local.embedding_dim > 0, p + "local embedding sizes");
  require(local.time_bins >= 0 && (local.time_bins == 0 || local.time_dim > 0), p + "local time embedding sizes");
  require(local.hidden > local.embeddings_dim(), p + "local.hidden must exceed the embeddings' width");
  require(local.dropout >= 0 && local.dropout < 1, p + "local.dropout must be in [0, 1)");
  require(local.actions >= 2, p + "local.actions must be >= 2");
}

MapperInput parse_mapper_input(std::string_view name) {
  if (name == "rgb") return MapperInput::Rgb;
  if (name == "depth") return MapperInput::Depth;
  throw Error("mapper input '" + std::string(name) + "': unknown (expected rgb or depth)");
}

const char* mapper_input_name(MapperInput input) { return input == MapperInput::Depth ? "depth" : "rgb"; }

void write_slam_info(const std::string& dir, MapperInput input) {
  const std::filesystem::path path = std::filesystem::path(dir) / "slam.json";
  std::ofstream out(path);
  out << nlohmann::json{{"mapper_input", mapper_input_name(input)}}.dump(1) << "\n";
  out.close();
  require(out.good(), "weights: cannot write " + path.string());
}

MapperInput read_slam_info(const std::string& dir) {
  const std::filesystem::path path = std::filesystem::path(dir) / "slam.json";
  if (!std::filesystem::exists(path)) return MapperInput::Rgb;
  const nlohmann::json j = read_json_file(path);
  if (!j.is_object() || !j.contains("mapper_input") || !j["mapper_input"].is_string())
    throw Error("weights: " + path.string() + " has no string 'mapper_input'");
  try {
    return parse_mapper_input(j["mapper_input"].get<std::string>());
  } catch (const Error& e) {
    throw Error("weights: " + path.string() + ": " + e.what());
  }
}

Arch Arch::paper() { return Arch{}; }

Arch Arch::small() {
  Arch a;
  a.name = "small";
  // Half-width ResNet10-style trunks: ~1/8 of ResNet18's convolution FLOPs.
  a.mapper.trunk = {32, {1, 1, 1, 1}};
  a.mapper.hidden = 512;
  a.pose.channels = {32, 32, 16};
  a.pose.hidden = 256;
  a.pose.head_hidden = 64;
  a.global.G = 120;
  a.global.hidden = 256;
  a.global.hidden2 = 128;
  a.local.trunk = {32, {1, 1, 1, 1}};
  a.local.hidden = 256;
  a.local.time_bins = 25;  // steps since the last global goal (one goal every 25 steps)
  a.local.time_dim = 8;
  return a;
}

Arch Arch::tiny() {
  Arch a;
  a.name = "tiny";
  a.frame_size = 64;
  a.vision_range = 32;
  a.mapper.trunk = {8, {1, 1, 1, 1}};
  a.mapper.reduce_channels = 16;
  a.mapper.hidden = 64;
  a.pose.channels = {8, 8, 8};
  a.pose.hidden = 32;
  a.pose.head_hidden = 16;
  a.global.G = 32;
  a.global.channels = {8, 8, 8, 8, 8};
  a.global.hidden = 32;
  a.global.hidden2 = 16;
  a.global.orientation_dim = 4;
  a.local.trunk = {8, {1, 1, 1, 1}};
  a.local.reduce_channels = 16;
  a.local.hidden = 32;
  a.local.embedding_dim = 4;
  a.local.time_bins = 25;
  a.local.time_dim = 4;
  return a;
}

Arch Arch::by_name(std::string_view name) {
  Arch a;
  if (name == "paper") a = paper();
  else if (name == "small") a = small();
  else if (name == "tiny") a = tiny();
  else throw Error("arch '" + std::string(name) + "': unknown (expected paper, small or tiny)");
  a.validate();
  return a;
}

}  // namespace ans::networks
