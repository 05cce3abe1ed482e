#pragma once
// The Neural SLAM module's training memory: a FIFO of (previous frame, current frame, odometry change) ->
// (ground-truth egocentric map, true pose change) samples, stored compactly in one preallocated byte arena.
// No LibTorch here (plain buffers; trainer/slam_update.h turns a batch into tensors).
//
// Per sample: a 32-byte header (odometry and true change as floats, frame sizes), the 2 x V x V ground truth of the
// current and of the previous frame as bits (the projection is binary), and both frames as uint8 RGB (raw) or PNG/JPEG bytes. The reference stores
// floats: ~425 KB a sample, ~212 GB for 500,000. Raw uint8 is 99,360 B (49.7 GB for 500,000 at 128 x 128, V = 64),
// so the default codec is JPEG (docs/LEARNING.md has measured sizes). The FIFO drops the oldest samples when either
// `capacity` samples or `max_bytes` of arena are used. Not thread-safe: one trainer thread owns it.
#include <cstddef>
#include <cstdint>
#include <iosfwd>
#include <memory>
#include <string>
#include <span>
#include <string_view>
#include <vector>

#include "common/geometry.h"
#include "common/rng.h"

namespace ans::trainer {

enum class FrameCodec { Raw, Png, Jpeg };
FrameCodec parse_frame_codec(std::string_view name);  // "raw", "png", "jpeg"; throws ans::Error otherwise

struct SlamMemoryConfig {
  size_t capacity = 500000;        // samples
  size_t max_bytes = 8ull << 30;   // arena: reserved up front, pages committed as they fill
  int frame_size = 128;            // frames are S x S x 3 uint8 (HWC, RGB)
  int vision_range = 64;           // ground truth is 2 x V x V
  FrameCodec codec = FrameCodec::Jpeg;
  int jpeg_quality = 90;
  // false: no frames are stored (--mapper-input depth trains the pose estimator on the projections alone); batches
  // then have empty rgb_prev / rgb_curr.
  bool frames = true;
  void validate() const;
};

struct SlamSampleView {
  std::span<const uint8_t> rgb_prev, rgb_curr;  // S x S x 3
  std::span<const float> gt_ego;                // 2 x V x V (obstacle, explored); > 0.5 counts as 1
  std::span<const float> gt_ego_prev;           // the previous frame's, same layout; empty = unknown (zeros)
  Pose2 odometry;                               // noisy pose change prev -> curr (previous frame)
  Pose2 true_change;                            // ground-truth pose change
};

// A gathered batch, contiguous, ready for torch::from_blob.
struct SlamBatch {
  int size = 0;
  std::vector<uint8_t> rgb_prev, rgb_curr;  // N x S x S x 3
  std::vector<float> gt_ego, gt_ego_prev;   // N x 2 x V x V, 0/1
  std::vector<float> odometry, true_change; // N x 3 (dx, dy, dtheta)
};

class SlamMemory {
 public:
  explicit SlamMemory(const SlamMemoryConfig& config);
  const SlamMemoryConfig& config() const { return cfg_; }

  // Throws ans::Error on wrong buffer sizes or a sample larger than the whole arena.
  void push(const SlamSampleView& sample);
  size_t size() const { return count_; }
  uint64_t pushed() const { return next_id_; }   // samples ever pushed; sample ids are 0, 1, 2, ...
  uint64_t id(size_t index) const;               // index 0 = oldest live sample
  size_t bytes_used() const { return live_bytes_; }  // encoded bytes of live samples
  size_t bytes_per_slot() const { return sizeof(Record); }  // bookkeeping per sample besides its bytes

  // Bytes of one raw-encoded sample (header + two bit-packed maps + two uint8 frames).
  static size_t raw_sample_bytes(int frame_size, int vision_range);

  // The live samples in age order, as encoded (no re-encoding), with the id counter: checkpoints. load() replaces
  // the contents; it throws ans::Error naming `what` when the file was written with another frame size, vision
  // range or codec, or is truncated. Files of the previous format (one map per sample) load with the previous
  // frame's map unknown (zeros) into a memory that stores frames.
  void save(std::ostream& out) const;
  void load(std::istream& in, const std::string& what);

  void gather(std::span<const size_t> indices, SlamBatch& out) const;  // decodes in parallel
  void sample(size_t n, Rng& rng, SlamBatch& out) const;               // uniform with replacement

 private:
  struct Record {
    uint64_t offset = 0;
    uint32_t bytes = 0;
    uint64_t id = 0;
  };
  const Record& record(size_t index) const { return ring_[(head_ + index) % ring_.size()]; }
  void evict_oldest();
  size_t allocate(size_t bytes);
  std::vector<uint8_t> encode(std::span<const uint8_t> rgb) const;
  void decode(const uint8_t* data, size_t bytes, uint8_t* out) const;

  SlamMemoryConfig cfg_;
  size_t frame_bytes_, bits_bytes_;
  std::unique_ptr<uint8_t[]> arena_;  // default-initialised: untouched pages cost no RAM
  std::vector<Record> ring_;
  size_t head_ = 0, count_ = 0, tail_ = 0, live_bytes_ = 0;
  uint64_t next_id_ = 0;
};

}  // namespace ans::trainer
