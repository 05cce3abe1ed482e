#include "trainer/slam_memory.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cstring>
#include <istream>
#include <ostream>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>

#include "common/error.h"

namespace ans::trainer {
namespace {

struct Header {
  float odometry[3];
  float true_change[3];
  uint32_t prev_bytes, curr_bytes;
};
static_assert(sizeof(Header) == 32);

}  // namespace

FrameCodec parse_frame_codec(std::string_view name) {
  if (name == "raw") return FrameCodec::Raw;
  if (name == "png") return FrameCodec::Png;
  if (name == "jpeg") return FrameCodec::Jpeg;
  throw Error("slam memory: unknown frame codec '" + std::string(name) + "' (expected raw, png or jpeg)");
}

void SlamMemoryConfig::validate() const {
  require(capacity > 0, "slam memory: capacity must be positive");
  require(frame_size > 0 && vision_range > 0 && vision_range % 4 == 0,
          "slam memory: frame_size must be positive and vision_range a positive multiple of 4");
  require(max_bytes >= SlamMemory::raw_sample_bytes(frame_size, vision_range),
          "slam memory: max_bytes must hold at least one raw sample");
  require(jpeg_quality >= 1 && jpeg_quality <= 100, "slam memory: jpeg_quality must be in [1, 100]");
}

size_t SlamMemory::raw_sample_bytes(int S, int V) {
  return sizeof(Header) + static_cast<size_t>(2) * 2 * V * V / 8 + static_cast<size_t>(2) * S * S * 3;
}

SlamMemory::SlamMemory(const SlamMemoryConfig& config)
    : cfg_((config.validate(), config)),
      frame_bytes_(static_cast<size_t>(config.frame_size) * config.frame_size * 3),
      bits_bytes_(static_cast<size_t>(2) * config.vision_range * config.vision_range / 8),
      arena_(new uint8_t[config.max_bytes]),
      ring_(config.capacity) {}

uint64_t SlamMemory::id(size_t index) const {
  require(index < count_, "slam memory: index out of range");
  return record(index).id;
}

void SlamMemory::evict_oldest() {
  live_bytes_ -= ring_[head_].bytes;
  head_ = (head_ + 1) % ring_.size();
  --count_;
}

// Circular log: records lie in age order from the oldest; a sample goes at tail_, or at 0 when it does not fit
// before the end, after evicting what it would overwrite (always the oldest samples).
size_t SlamMemory::allocate(size_t bytes) {
  require(bytes <= cfg_.max_bytes, "slam memory: a sample of " + std::to_string(bytes) + " bytes exceeds max_bytes");
  if (count_ == ring_.size()) evict_oldest();
  size_t at = tail_;
  if (at + bytes > cfg_.max_bytes) {
    // Wrapping: samples at or after tail_ are older than everything before it; they go first.
    while (count_ > 0 && ring_[head_].offset >= tail_) evict_oldest();
    at = 0;
  }
  auto overlaps = [&](const Record& r) { return r.offset < at + bytes && at < r.offset + r.bytes; };
  while (count_ > 0 && overlaps(ring_[head_])) evict_oldest();
  tail_ = at + bytes;
  return at;
}

std::vector<uint8_t> SlamMemory::encode(std::span<const uint8_t> rgb) const {
  if (cfg_.codec == FrameCodec::Raw) return {rgb.begin(), rgb.end()};
  const cv::Mat in(cfg_.frame_size, cfg_.frame_size, CV_8UC3, const_cast<uint8_t*>(rgb.data()));
  cv::Mat bgr;
  cv::cvtColor(in, bgr, cv::COLOR_RGB2BGR);
  std::vector<uint8_t> out;
  if (cfg_.codec == FrameCodec::Png) {
    cv::imencode(".png", bgr, out, {cv::IMWRITE_PNG_COMPRESSION, 1});
  } else {
    cv::imencode(".jpg", bgr, out, {cv::IMWRITE_JPEG_QUALITY, cfg_.jpeg_quality});
  }
  return out;
}

void SlamMemory::decode(const uint8_t* data, size_t bytes, uint8_t* out) const {
  if (cfg_.codec == FrameCodec::Raw) {
    std::memcpy(out, data, frame_bytes_);
    return;
  }
  const cv::Mat buf(1, static_cast<int>(bytes), CV_8UC1, const_cast<uint8_t*>(data));
  const cv::Mat bgr = cv::imdecode(buf, cv::IMREAD_COLOR);
  if (bgr.rows != cfg_.frame_size || bgr.cols != cfg_.frame_size) throw Error("slam memory: corrupt frame");
  cv::Mat rgb(cfg_.frame_size, cfg_.frame_size, CV_8UC3, out);
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
}

void SlamMemory::push(const SlamSampleView& s) {
  const size_t cells = static_cast<size_t>(cfg_.vision_range) * cfg_.vision_range;
  require(!cfg_.frames || (s.rgb_prev.size() == frame_bytes_ && s.rgb_curr.size() == frame_bytes_),
          "slam memory: frames must be frame_size x frame_size x 3 bytes");
  require(s.gt_ego.size() == 2 * cells, "slam memory: ground truth must be 2 x V x V floats");
  require(s.gt_ego_prev.empty() || s.gt_ego_prev.size() == 2 * cells,
          "slam memory: the previous ground truth must be 2 x V x V floats (or none)");
  std::vector<uint8_t> prev, curr;
  if (cfg_.frames) prev = encode(s.rgb_prev), curr = encode(s.rgb_curr);
  const size_t bytes = sizeof(Header) + 2 * bits_bytes_ + prev.size() + curr.size();
  const size_t at = allocate(bytes);
  uint8_t* p = arena_.get() + at;
  Header h{{static_cast<float>(s.odometry.x), static_cast<float>(s.odometry.y), static_cast<float>(s.odometry.theta)},
           {static_cast<float>(s.true_change.x), static_cast<float>(s.true_change.y),
            static_cast<float>(s.true_change.theta)},
           static_cast<uint32_t>(prev.size()), static_cast<uint32_t>(curr.size())};
  std::memcpy(p, &h, sizeof h);
  uint8_t* bits = p + sizeof h;
  std::memset(bits, 0, 2 * bits_bytes_);
  for (size_t k = 0; k < 2 * cells; ++k) {
    if (s.gt_ego[k] > 0.5f) bits[k >> 3] |= static_cast<uint8_t>(1u << (k & 7));
  }
  uint8_t* bits_prev = bits + bits_bytes_;
  for (size_t k = 0; k < s.gt_ego_prev.size(); ++k) {
    if (s.gt_ego_prev[k] > 0.5f) bits_prev[k >> 3] |= static_cast<uint8_t>(1u << (k & 7));
  }
  // A frameless memory stores no frames: an empty vector's data() may be null, which memcpy must not get even
  // for 0 bytes (UBSan, in the whole-suite sanitizer run).
  if (!prev.empty()) std::memcpy(bits + 2 * bits_bytes_, prev.data(), prev.size());
  if (!curr.empty()) std::memcpy(bits + 2 * bits_bytes_ + prev.size(), curr.data(), curr.size());
  ring_[(head_ + count_) % ring_.size()] = {at, static_cast<uint32_t>(bytes), next_id_++};
  ++count_;
  live_bytes_ += bytes;
}

namespace {
constexpr uint32_t kMemoryMagicV1 = 0x314d5341;  // "ASM1": one map per sample
constexpr uint32_t kMemoryMagic = 0x324d5341;    // "ASM2": the current and the previous frame's map
template <typename T>
void put(std::ostream& o, const T& v) { o.write(reinterpret_cast<const char*>(&v), sizeof v); }
template <typename T>
void get(std::istream& i, T& v, const std::string& what) {
  i.read(reinterpret_cast<char*>(&v), sizeof v);
  require(i.good(), what + ": truncated");
}
}  // namespace

void SlamMemory::save(std::ostream& o) const {
  put(o, kMemoryMagic);
  put(o, static_cast<int32_t>(cfg_.frame_size));
  put(o, static_cast<int32_t>(cfg_.vision_range));
  put(o, static_cast<int32_t>(cfg_.codec));
  put(o, static_cast<uint64_t>(count_));
  put(o, next_id_);
  for (size_t i = 0; i < count_; ++i) {
    const Record& r = record(i);
    put(o, r.id);
    put(o, r.bytes);
    o.write(reinterpret_cast<const char*>(arena_.get() + r.offset), r.bytes);
  }
  require(o.good(), "slam memory: write failed");
}

void SlamMemory::load(std::istream& in, const std::string& what) {
  uint32_t magic = 0;
  int32_t S = 0, V = 0, codec = 0;
  uint64_t n = 0, next = 0;
  get(in, magic, what);
  require(magic == kMemoryMagic || magic == kMemoryMagicV1, what + ": not a slam memory file");
  const bool v1 = magic == kMemoryMagicV1;
  require(!v1 || cfg_.frames, what + ": an older memory (one map per sample) cannot train --mapper-input depth");
  get(in, S, what), get(in, V, what), get(in, codec, what), get(in, n, what), get(in, next, what);
  require(S == cfg_.frame_size && V == cfg_.vision_range && codec == static_cast<int32_t>(cfg_.codec),
          what + ": written with another frame size, vision range or codec");
  head_ = count_ = tail_ = live_bytes_ = 0;
  for (uint64_t k = 0; k < n; ++k) {
    uint64_t id = 0;
    uint32_t bytes = 0;
    get(in, id, what), get(in, bytes, what);
    require(bytes >= sizeof(Header) + (v1 ? 1 : 2) * bits_bytes_, what + ": corrupt sample size");
    // v1: header + map + frames -> header + map + zero map + frames.
    const uint32_t stored = v1 ? static_cast<uint32_t>(bytes + bits_bytes_) : bytes;
    const size_t at = allocate(stored);
    uint8_t* p = arena_.get() + at;
    if (v1) {
      const size_t head = sizeof(Header) + bits_bytes_;
      in.read(reinterpret_cast<char*>(p), static_cast<std::streamsize>(head));
      std::memset(p + head, 0, bits_bytes_);
      in.read(reinterpret_cast<char*>(p + head + bits_bytes_), static_cast<std::streamsize>(bytes - head));
    } else {
      in.read(reinterpret_cast<char*>(p), bytes);
    }
    require(in.good(), what + ": truncated");
    Header h;
    std::memcpy(&h, p, sizeof h);
    require(sizeof(Header) + 2 * bits_bytes_ + h.prev_bytes + h.curr_bytes == stored &&
                (cfg_.frames || h.prev_bytes + h.curr_bytes == 0),
            what + ": corrupt sample (frame sizes do not add up)");
    ring_[(head_ + count_) % ring_.size()] = {at, stored, id};
    ++count_;
    live_bytes_ += stored;
  }
  next_id_ = next;
}

void SlamMemory::gather(std::span<const size_t> indices, SlamBatch& out) const {
  for (size_t i : indices) require(i < count_, "slam memory: gather index out of range");
  const size_t n = indices.size(), cells2 = 2 * static_cast<size_t>(cfg_.vision_range) * cfg_.vision_range;
  out.size = static_cast<int>(n);
  out.rgb_prev.resize(cfg_.frames ? n * frame_bytes_ : 0);
  out.rgb_curr.resize(cfg_.frames ? n * frame_bytes_ : 0);
  out.gt_ego.resize(n * cells2);
  out.gt_ego_prev.resize(n * cells2);
  out.odometry.resize(n * 3);
  out.true_change.resize(n * 3);
  tbb::parallel_for(size_t{0}, n, [&](size_t b) {
    const Record& r = record(indices[b]);
    const uint8_t* p = arena_.get() + r.offset;
    Header h;
    std::memcpy(&h, p, sizeof h);
    std::copy(h.odometry, h.odometry + 3, out.odometry.begin() + 3 * b);
    std::copy(h.true_change, h.true_change + 3, out.true_change.begin() + 3 * b);
    const uint8_t* bits = p + sizeof h;
    float* gt = out.gt_ego.data() + b * cells2;
    for (size_t k = 0; k < cells2; ++k) gt[k] = static_cast<float>((bits[k >> 3] >> (k & 7)) & 1u);
    const uint8_t* bits_prev = bits + bits_bytes_;
    float* gt_prev = out.gt_ego_prev.data() + b * cells2;
    for (size_t k = 0; k < cells2; ++k) gt_prev[k] = static_cast<float>((bits_prev[k >> 3] >> (k & 7)) & 1u);
    if (!cfg_.frames) return;
    const uint8_t* frames = bits + 2 * bits_bytes_;
    decode(frames, h.prev_bytes, out.rgb_prev.data() + b * frame_bytes_);
    decode(frames + h.prev_bytes, h.curr_bytes, out.rgb_curr.data() + b * frame_bytes_);
  });
}

void SlamMemory::sample(size_t n, Rng& rng, SlamBatch& out) const {
  require(count_ > 0, "slam memory: sampling from an empty memory");
  std::uniform_int_distribution<size_t> pick(0, count_ - 1);
  std::vector<size_t> idx(n);
  for (auto& i : idx) i = pick(rng);
  gather(idx, out);
}

}  // namespace ans::trainer
