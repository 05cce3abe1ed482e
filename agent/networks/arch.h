#pragma once
// Sizes of the learned modules (plain struct, no LibTorch): `paper` is the reference architecture of Active Neural
// SLAM (Chaplot et al. 2020), `small` trains at a useful speed on a 2-core CPU, `tiny` is for tests.
// docs/LEARNING.md lists what small and tiny change.
#include <array>
#include <string>
#include <string_view>

namespace ans::networks {

// What the Neural SLAM module's egocentric map comes from. Rgb: the mapper network on the RGB frame (the reference).
// Depth: a deviation (--mapper-input depth): the depth frame's geometric projection (server/nav/projection.h, the
// same the FBE baseline maps with) replaces the mapper network; the pose estimator then learns its odometry
// correction from two consecutive projections, the global and local policies are unchanged (the local policy still
// sees RGB). Recorded in a weights folder's slam.json (write_slam_info) so an agent cannot mix the two.
enum class MapperInput { Rgb, Depth };
MapperInput parse_mapper_input(std::string_view name);  // "rgb" | "depth"; throws ans::Error otherwise
const char* mapper_input_name(MapperInput input);
// slam.json in a weights folder: {"mapper_input": "rgb" | "depth"}. Folders without it hold rgb weights.
void write_slam_info(const std::string& dir, MapperInput input);
MapperInput read_slam_info(const std::string& dir);  // throws ans::Error naming the file when malformed

// ResNet-style trunk (BasicBlocks): conv 7x7/2 -> max-pool 3x3/2 -> 4 stages of widths w, 2w, 4w, 8w (stride 2 from
// the second on). width 64, blocks {2,2,2,2} is ResNet18's conv1..layer4 (512 x 4 x 4 for a 128 x 128 frame).
struct ResNetArch {
  int width = 64;
  std::array<int, 4> blocks{2, 2, 2, 2};
  int out_channels() const { return 8 * width; }
};

// Mapper: trunk -> 1x1 conv -> FC hidden (dropout) -> FC (64 * (V/8)^2) -> 64 x V/8 x V/8 -> 3 transposed convs
// (64 -> 32 -> 16 -> 2, k4 s2 p1) -> sigmoid -> 2 x V x V.
struct MapperArch {
  ResNetArch trunk;
  int reduce_channels = 64;  // the 1x1 conv after the trunk
  int hidden = 1024;
  double dropout = 0.5;
};

// Pose estimator: 4 x V x V -> conv k4 s2 -> conv k4 s2 -> conv k3 -> FC hidden (dropout) -> 3 heads (head_hidden
// -> 1) for the odometry correction (dx, dy metres; dtheta radians).
struct PoseArch {
  std::array<int, 3> channels{64, 32, 16};
  int hidden = 1024;
  int head_hidden = 128;
  double dropout = 0.5;
};

// Global policy: 8 x G x G -> 5 x (conv 3x3 [+ max-pool 2 before the first four]) -> FC hidden (+ orientation
// embedding) -> FC hidden2 -> critic (1) and a 2-D diagonal Gaussian actor (mean head, learned log-std).
struct GlobalArch {
  int G = 240;
  std::array<int, 5> channels{32, 64, 128, 64, 32};
  int hidden = 512;
  int hidden2 = 256;
  int orientation_bins = 72;  // 5 deg
  int orientation_dim = 8;
};

// Local policy: trunk(RGB) -> 1x1 conv -> FC (hidden - embeddings, dropout) ++ embeddings of the binned angle,
// distance (and time) to the short-term goal -> FC hidden -> GRU hidden -> `actions` logits.
struct LocalArch {
  ResNetArch trunk;
  int reduce_channels = 64;
  int hidden = 512;
  int angle_bins = 72;  // 5 deg
  int distance_bins = 24;  // binning.h
  int embedding_dim = 8;
  int time_bins = 0;  // 0: no time embedding (the reference has none)
  int time_dim = 0;
  double dropout = 0.5;
  int actions = 3;  // forward, turn left, turn right (motion::Action order)
  int embeddings_dim() const { return 2 * embedding_dim + (time_bins > 0 ? time_dim : 0); }
};

struct Arch {
  std::string name = "paper";
  int frame_size = 128;    // RGB frames are frame_size x frame_size
  int vision_range = 64;   // V: egocentric patch side in cells (64 x 5 cm = 3.2 m)
  double cell_m = 0.05;    // map cell side
  MapperArch mapper;
  PoseArch pose;
  GlobalArch global;
  LocalArch local;

  void validate() const;  // throws ans::Error naming the field

  static Arch paper();
  static Arch small();
  static Arch tiny();
  static Arch by_name(std::string_view name);  // "paper", "small", "tiny"; throws ans::Error otherwise
};

}  // namespace ans::networks
