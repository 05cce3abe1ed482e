// The SLAM memory: byte counts, exact round trips, FIFO by count and by bytes (with arena wrap-around), codecs.
#include <cmath>
#include <cstring>
#include <random>
#include <sstream>

#include "common/error.h"
#include "trainer/slam_memory.h"

namespace ans::trainer {
namespace {

constexpr int S = 32, V = 16;

// A deterministic sample per id: smooth frames (a gradient and a bar whose position depends on id), a map.
struct Owned {
  std::vector<uint8_t> prev, curr;
  std::vector<float> gt;
  Pose2 odo, truth;
  SlamSampleView view() const { return {prev, curr, gt, {}, odo, truth}; }
};

Owned make_sample(uint64_t id, int s = S, int v = V) {
  Owned o;
  o.prev.resize(static_cast<size_t>(s) * s * 3);
  o.curr.resize(o.prev.size());
  for (int r = 0; r < s; ++r) {
    for (int c = 0; c < s; ++c) {
      for (int k = 0; k < 3; ++k) {
        const size_t i = (static_cast<size_t>(r) * s + c) * 3 + k;
        const bool bar = std::abs(r - static_cast<int>(id * 3 % s)) < 3;
        o.prev[i] = static_cast<uint8_t>(bar ? 240 : 4 * r + 2 * k);
        o.curr[i] = static_cast<uint8_t>(bar ? 30 : 4 * c + 3 * k + 10);
      }
    }
  }
  o.gt.resize(2 * static_cast<size_t>(v) * v);
  for (size_t k = 0; k < o.gt.size(); ++k) o.gt[k] = ((k * 7 + id) % 5 == 0) ? 1.0f : 0.0f;
  o.odo = {0.25 + 0.001 * id, -0.01, 0.02};
  o.truth = {0.24, 0.005 * id, -0.03};
  return o;
}

void expect_matches(const SlamBatch& b, int slot, const Owned& o, int max_pixel_error) {
  const size_t fb = o.prev.size(), gb = o.gt.size();
  int worst = 0;
  for (size_t k = 0; k < fb; ++k) {
    worst = std::max(worst, std::abs(int(b.rgb_prev[slot * fb + k]) - int(o.prev[k])));
    worst = std::max(worst, std::abs(int(b.rgb_curr[slot * fb + k]) - int(o.curr[k])));
  }
  EXPECT_LE(worst, max_pixel_error);
  for (size_t k = 0; k < gb; ++k) ASSERT_EQ(b.gt_ego[slot * gb + k], o.gt[k]) << k;
  EXPECT_FLOAT_EQ(b.odometry[3 * slot], static_cast<float>(o.odo.x));
  EXPECT_FLOAT_EQ(b.true_change[3 * slot + 1], static_cast<float>(o.truth.y));
}

SlamMemoryConfig config(FrameCodec codec, size_t capacity, size_t max_bytes) {
  SlamMemoryConfig c;
  c.frame_size = S;
  c.vision_range = V;
  c.codec = codec;
  c.capacity = capacity;
  c.max_bytes = max_bytes;
  return c;
}

TEST(SlamMemory, RawSampleByteCount) {
  // 32-byte header + 2 x 64 x 64 bits for the current and the previous frame + two 128 x 128 x 3 frames.
  EXPECT_EQ(SlamMemory::raw_sample_bytes(128, 64), 32u + 2u * 1024u + 2u * 49152u);
  // So 500,000 raw samples need 49.7 GB: over the 8 GB target, hence the JPEG default.
  EXPECT_GT(500000.0 * SlamMemory::raw_sample_bytes(128, 64), 8e9);
  SlamMemory m(config(FrameCodec::Raw, 10, 1 << 20));
  for (uint64_t id = 0; id < 4; ++id) m.push(make_sample(id).view());
  EXPECT_EQ(m.bytes_used(), 4 * SlamMemory::raw_sample_bytes(S, V));
}

TEST(SlamMemory, FifoByCountKeepsTheNewest) {
  SlamMemory m(config(FrameCodec::Raw, 5, 1 << 20));
  for (uint64_t id = 0; id < 8; ++id) m.push(make_sample(id).view());
  ASSERT_EQ(m.size(), 5u);
  EXPECT_EQ(m.pushed(), 8u);
  SlamBatch b;
  const std::vector<size_t> idx{0, 1, 2, 3, 4};
  m.gather(idx, b);
  for (size_t i = 0; i < 5; ++i) {
    EXPECT_EQ(m.id(i), 3 + i);
    expect_matches(b, static_cast<int>(i), make_sample(3 + i), 0);
  }
}

TEST(SlamMemory, FifoByBytesSurvivesArenaWrapAround) {
  const size_t raw = SlamMemory::raw_sample_bytes(S, V);
  SlamMemory m(config(FrameCodec::Raw, 100, raw * 7 / 2));  // room for 3 and a half samples
  for (uint64_t id = 0; id < 23; ++id) {
    m.push(make_sample(id).view());
    ASSERT_LE(m.size(), 3u);
    ASSERT_LE(m.bytes_used(), raw * 7 / 2);
    ASSERT_EQ(m.id(m.size() - 1), id);
  }
  SlamBatch b;
  std::vector<size_t> idx(m.size());
  for (size_t i = 0; i < idx.size(); ++i) idx[i] = i;
  m.gather(idx, b);
  for (size_t i = 0; i < idx.size(); ++i) {
    EXPECT_EQ(m.id(i), 23 - idx.size() + i);  // consecutive: nothing lost out of order
    expect_matches(b, static_cast<int>(i), make_sample(m.id(i)), 0);
  }
}

TEST(SlamMemory, VariableSizeJpegKeepsContentsAcrossWraps) {
  SlamMemory m(config(FrameCodec::Jpeg, 1000, 40000));
  for (uint64_t id = 0; id < 60; ++id) m.push(make_sample(id).view());
  ASSERT_GT(m.size(), 2u);
  SlamBatch b;
  std::vector<size_t> idx(m.size());
  for (size_t i = 0; i < idx.size(); ++i) idx[i] = i;
  m.gather(idx, b);
  for (size_t i = 0; i < idx.size(); ++i) {
    EXPECT_EQ(m.id(i), 60 - idx.size() + i);
    expect_matches(b, static_cast<int>(i), make_sample(m.id(i)), 40);  // lossy, but close
  }
}

TEST(SlamMemory, PngIsLossless) {
  SlamMemory m(config(FrameCodec::Png, 4, 1 << 20));
  m.push(make_sample(7).view());
  SlamBatch b;
  const std::vector<size_t> idx{0};
  m.gather(idx, b);
  expect_matches(b, 0, make_sample(7), 0);
  EXPECT_LT(m.bytes_used(), SlamMemory::raw_sample_bytes(S, V));
}

TEST(SlamMemory, SamplingIsReproducible) {
  SlamMemory m(config(FrameCodec::Raw, 16, 1 << 20));
  for (uint64_t id = 0; id < 10; ++id) m.push(make_sample(id).view());
  Rng r1 = make_rng(9), r2 = make_rng(9);
  SlamBatch a, b;
  m.sample(6, r1, a);
  m.sample(6, r2, b);
  EXPECT_EQ(a.odometry, b.odometry);
  EXPECT_EQ(a.rgb_curr, b.rgb_curr);
}

// The previous frame's map travels with the sample (the depth-input pose estimator's other input); a memory
// without frames (--mapper-input depth) stores the maps and poses only.
TEST(SlamMemory, PreviousMapsRoundTripAndFramelessMemoriesStoreNoFrames) {
  for (const bool frames : {true, false}) {
    SlamMemoryConfig c = config(FrameCodec::Raw, 10, 1 << 20);
    c.frames = frames;
    SlamMemory m(c);
    std::vector<Owned> owned;
    std::vector<std::vector<float>> prev_maps;
    for (uint64_t id = 0; id < 3; ++id) {
      owned.push_back(make_sample(id));
      prev_maps.push_back(make_sample(id + 7).gt);
    }
    for (uint64_t id = 0; id < 3; ++id) {
      SlamSampleView v = owned[id].view();
      v.gt_ego_prev = prev_maps[id];
      if (!frames) v.rgb_prev = v.rgb_curr = {};  // not needed, not stored
      m.push(v);
    }
    EXPECT_EQ(m.bytes_used(), 3 * (frames ? SlamMemory::raw_sample_bytes(S, V) : 32u + 2u * 2 * V * V / 8));
    SlamBatch b;
    const std::vector<size_t> idx{2, 0};
    m.gather(idx, b);
    ASSERT_EQ(b.gt_ego_prev.size(), 2u * 2 * V * V);
    EXPECT_EQ(std::vector<float>(b.gt_ego_prev.begin(), b.gt_ego_prev.begin() + 2 * V * V), prev_maps[2]);
    EXPECT_EQ(std::vector<float>(b.gt_ego_prev.begin() + 2 * V * V, b.gt_ego_prev.end()), prev_maps[0]);
    if (frames) {
      expect_matches(b, 0, owned[2], 0);
    } else {
      EXPECT_TRUE(b.rgb_prev.empty() && b.rgb_curr.empty());
      for (size_t k = 0; k < owned[2].gt.size(); ++k) ASSERT_EQ(b.gt_ego[k], owned[2].gt[k]);
    }
  }
}

// A memory.bin of the previous format (magic ASM1: one map per sample), written byte by byte here as that
// version did, loads with the previous frame's map unknown (zeros); a frameless memory refuses it.
TEST(SlamMemory, TheOlderFormatLoadsWithUnknownPreviousMaps) {
  const size_t bits = 2 * V * V / 8, frame = static_cast<size_t>(S) * S * 3;
  std::ostringstream f;
  auto put = [&](const auto& v) { f.write(reinterpret_cast<const char*>(&v), sizeof v); };
  put(uint32_t{0x314d5341}), put(int32_t{S}), put(int32_t{V}), put(int32_t{0} /* raw */);
  put(uint64_t{2}), put(uint64_t{9});
  std::vector<Owned> owned{make_sample(4), make_sample(5)};
  for (uint64_t k = 0; k < 2; ++k) {
    const Owned& o = owned[k];
    put(uint64_t{7 + k}), put(static_cast<uint32_t>(32 + bits + 2 * frame));
    const float header[6] = {static_cast<float>(o.odo.x), static_cast<float>(o.odo.y), static_cast<float>(o.odo.theta),
                             static_cast<float>(o.truth.x), static_cast<float>(o.truth.y),
                             static_cast<float>(o.truth.theta)};
    f.write(reinterpret_cast<const char*>(header), sizeof header);
    put(static_cast<uint32_t>(frame)), put(static_cast<uint32_t>(frame));
    std::vector<uint8_t> packed(bits, 0);
    for (size_t i = 0; i < o.gt.size(); ++i)
      if (o.gt[i] > 0.5f) packed[i >> 3] |= static_cast<uint8_t>(1u << (i & 7));
    f.write(reinterpret_cast<const char*>(packed.data()), static_cast<std::streamsize>(bits));
    f.write(reinterpret_cast<const char*>(o.prev.data()), static_cast<std::streamsize>(frame));
    f.write(reinterpret_cast<const char*>(o.curr.data()), static_cast<std::streamsize>(frame));
  }
  SlamMemory m(config(FrameCodec::Raw, 10, 1 << 20));
  std::istringstream in(f.str());
  m.load(in, "v1 memory");
  ASSERT_EQ(m.size(), 2u);
  EXPECT_EQ(m.id(1), 8u);
  EXPECT_EQ(m.pushed(), 9u);
  SlamBatch b;
  const std::vector<size_t> idx{0, 1};
  m.gather(idx, b);
  expect_matches(b, 0, owned[0], 0);
  expect_matches(b, 1, owned[1], 0);
  for (float v : b.gt_ego_prev) ASSERT_EQ(v, 0.0f);
  // Saved again, it is the current format and round-trips.
  std::stringstream again;
  m.save(again);
  SlamMemory m2(config(FrameCodec::Raw, 10, 1 << 20));
  m2.load(again, "v2 memory");
  SlamBatch b2;
  m2.gather(idx, b2);
  EXPECT_EQ(b2.rgb_curr, b.rgb_curr);
  EXPECT_EQ(b2.gt_ego, b.gt_ego);
  SlamMemoryConfig frameless = config(FrameCodec::Raw, 10, 1 << 20);
  frameless.frames = false;
  SlamMemory m3(frameless);
  std::istringstream in3(f.str());
  EXPECT_THROW(m3.load(in3, "v1 memory"), Error);
}

TEST(SlamMemory, RejectsBadInput) {
  EXPECT_THROW(parse_frame_codec("webp"), Error);
  EXPECT_THROW(SlamMemory(config(FrameCodec::Raw, 0, 1 << 20)), Error);
  EXPECT_THROW(SlamMemory(config(FrameCodec::Raw, 4, 100)), Error);
  SlamMemory m(config(FrameCodec::Raw, 4, 1 << 20));
  Owned o = make_sample(0);
  o.prev.pop_back();
  EXPECT_THROW(m.push(o.view()), Error);
  SlamBatch b;
  Rng rng = make_rng(1);
  EXPECT_THROW(m.sample(1, rng, b), Error);
  const std::vector<size_t> idx{0};
  EXPECT_THROW(m.gather(idx, b), Error);
}

}  // namespace
}  // namespace ans::trainer
