#include "agent/worker/trainer_wire.h"

#include <zlib.h>

#include <algorithm>
#include <cmath>
#include <cstring>

#include "common/error.h"

namespace ans::worker::wire {
namespace {

bool finite(double v) { return std::isfinite(v); }

template <typename Seq>
void assign(Seq& seq, const std::vector<std::uint8_t>& v, std::size_t bound, const char* what) {
  require(v.size() <= bound, std::string("trainer wire: ") + what + " of " + std::to_string(v.size()) +
                                 " bytes exceeds the IDL bound of " + std::to_string(bound));
  seq.assign(v.begin(), v.end());
}

}  // namespace

void to_msg(const learned::StepSample& s, msg::StepSampleMsg& m) {
  m.env(s.env);
  m.episode(s.episode);
  m.step(s.step);
  const auto side = static_cast<std::size_t>(std::lround(std::sqrt(static_cast<double>(s.rgb.size()) / 3.0)));
  require(side * side * 3 == s.rgb.size(), "trainer wire: step sample rgb of " + std::to_string(s.rgb.size()) +
                                               " bytes is not S x S x 3");
  m.frame_side(static_cast<std::uint16_t>(side));
  assign(m.rgb(), s.rgb, msg::kMaxFrameBytes, "rgb");
  m.odom_dx_m(static_cast<float>(s.odometry.x));
  m.odom_dy_m(static_cast<float>(s.odometry.y));
  m.odom_dtheta_rad(static_cast<float>(s.odometry.theta));
  m.has_supervision(s.has_supervision);
  if (s.has_supervision) {
    const auto V = static_cast<std::size_t>(std::lround(std::sqrt(static_cast<double>(s.proj_bits.size()) * 4.0)));
    require(2 * V * V == 8 * s.proj_bits.size(), "trainer wire: proj_bits of " + std::to_string(s.proj_bits.size()) +
                                                     " bytes is not 2 x V x V bits");
    m.vision_range(static_cast<std::uint16_t>(V));
    assign(m.proj_bits(), s.proj_bits, msg::kMaxProjBitsBytes, "proj_bits");
  } else {
    m.vision_range(0);
    m.proj_bits().clear();
  }
  m.true_dx_m(static_cast<float>(s.true_change.x));
  m.true_dy_m(static_cast<float>(s.true_change.y));
  m.true_dtheta_rad(static_cast<float>(s.true_change.theta));
  m.local_bins({s.local_bins[0], s.local_bins[1], s.local_bins[2]});
  m.expert_action(s.expert_action);
  m.weights_version(s.weights_version);
}

void to_msg(const learned::GlobalSample& s, msg::GlobalSampleMsg& m) {
  m.env(s.env);
  m.episode(s.episode);
  m.decision(s.decision);
  require(s.G > 0 && s.maps.size() == static_cast<std::size_t>(8) * s.G * s.G,
          "trainer wire: global sample maps of " + std::to_string(s.maps.size()) + " bytes is not 8 x G x G, G = " +
              std::to_string(s.G));
  m.G(static_cast<std::uint16_t>(s.G));
  assign(m.maps(), s.maps, msg::kMaxGlobalMapBytes, "global maps");
  m.orientation_bin(s.orientation_bin);
  m.action({s.action[0], s.action[1]});
  m.log_prob(s.log_prob);
  m.value(s.value);
  m.reward(s.reward);
  m.done(s.done);
  m.weights_version(s.weights_version);
}

void to_msg(const learned::EpisodeSummary& s, msg::EpisodeSummaryMsg& m) {
  m.env(s.env);
  m.episode(s.episode);
  m.steps(s.steps);
  m.covered_m2(s.covered_m2);
  m.coverage_ratio(s.coverage_ratio);
  m.pose_error_m(s.pose_error_m);
  m.odometry_error_m(s.odometry_error_m);
  m.network_ms(s.network_ms);
  m.step_ms(s.step_ms);
  m.weights_version(s.weights_version);
}

std::optional<std::string> from_msg(const msg::StepSampleMsg& m, learned::StepSample& s) {
  const std::size_t S = m.frame_side(), V = m.vision_range();
  if (S == 0 || m.rgb().size() != S * S * 3) {
    return "rgb of " + std::to_string(m.rgb().size()) + " bytes does not match frame side " + std::to_string(S);
  }
  if (m.step() < 0) return "negative step " + std::to_string(m.step());
  if (m.expert_action() < -1 || m.expert_action() > 2) {
    return "expert action " + std::to_string(m.expert_action()) + " not in [-1, 2]";
  }
  for (int b : m.local_bins()) {
    if (b < 0) return "negative local bin " + std::to_string(b);
  }
  if (!finite(m.odom_dx_m()) || !finite(m.odom_dy_m()) || !finite(m.odom_dtheta_rad())) return "non-finite odometry";
  if (m.has_supervision()) {
    if (V == 0 || V % 4 != 0 || m.proj_bits().size() * 8 != 2 * V * V) {
      return "proj_bits of " + std::to_string(m.proj_bits().size()) + " bytes does not match vision range " +
             std::to_string(V);
    }
    if (!finite(m.true_dx_m()) || !finite(m.true_dy_m()) || !finite(m.true_dtheta_rad())) {
      return "non-finite true pose change";
    }
  }
  s.env = m.env();
  s.episode = m.episode();
  s.step = m.step();
  s.rgb.assign(m.rgb().begin(), m.rgb().end());
  s.odometry = {m.odom_dx_m(), m.odom_dy_m(), m.odom_dtheta_rad()};
  s.has_supervision = m.has_supervision();
  if (s.has_supervision) {
    s.proj_bits.assign(m.proj_bits().begin(), m.proj_bits().end());
    s.true_change = {m.true_dx_m(), m.true_dy_m(), m.true_dtheta_rad()};
  } else {
    s.proj_bits.clear();
    s.true_change = {};
  }
  s.local_bins = {m.local_bins()[0], m.local_bins()[1], m.local_bins()[2]};
  s.expert_action = m.expert_action();
  s.weights_version = m.weights_version();
  return std::nullopt;
}

std::optional<std::string> from_msg(const msg::GlobalSampleMsg& m, learned::GlobalSample& s) {
  const std::size_t G = m.G();
  if (G == 0 || m.maps().size() != 8 * G * G) {
    return "maps of " + std::to_string(m.maps().size()) + " bytes do not match G = " + std::to_string(G);
  }
  if (m.decision() < 0) return "negative decision " + std::to_string(m.decision());
  if (m.orientation_bin() < 0 || m.orientation_bin() >= 72) {
    return "orientation bin " + std::to_string(m.orientation_bin()) + " not in [0, 72)";
  }
  if (!finite(m.action()[0]) || !finite(m.action()[1]) || !finite(m.log_prob()) || !finite(m.value()) ||
      !finite(m.reward())) {
    return "non-finite action, log-prob, value or reward";
  }
  s.env = m.env();
  s.episode = m.episode();
  s.decision = m.decision();
  s.G = static_cast<std::int32_t>(G);
  s.maps.assign(m.maps().begin(), m.maps().end());
  s.orientation_bin = m.orientation_bin();
  s.action = {m.action()[0], m.action()[1]};
  s.log_prob = m.log_prob();
  s.value = m.value();
  s.reward = m.reward();
  s.done = m.done();
  s.weights_version = m.weights_version();
  return std::nullopt;
}

std::optional<std::string> from_msg(const msg::EpisodeSummaryMsg& m, learned::EpisodeSummary& s) {
  if (m.steps() < 0) return "negative steps";
  for (double v : {m.covered_m2(), m.coverage_ratio(), m.pose_error_m(), m.odometry_error_m(), m.network_ms(),
                   m.step_ms()}) {
    if (!finite(v) || v < 0) return "negative or non-finite episode metric";
  }
  s.env = m.env();
  s.episode = m.episode();
  s.steps = m.steps();
  s.covered_m2 = m.covered_m2();
  s.coverage_ratio = m.coverage_ratio();
  s.pose_error_m = m.pose_error_m();
  s.odometry_error_m = m.odometry_error_m();
  s.network_ms = m.network_ms();
  s.step_ms = m.step_ms();
  s.weights_version = m.weights_version();
  return std::nullopt;
}

std::size_t payload_bytes(const msg::StepSampleMsg& m) {
  return msg::StepSampleMsg::getCdrSerializedSize(m);
}
std::size_t payload_bytes(const msg::GlobalSampleMsg& m) {
  return msg::GlobalSampleMsg::getCdrSerializedSize(m);
}

std::uint32_t crc32(std::span<const std::uint8_t> bytes) {
  uLong c = ::crc32(0L, Z_NULL, 0);
  // zlib takes uInt lengths: feed in 1 GiB pieces.
  for (std::size_t off = 0; off < bytes.size();) {
    const std::size_t n = std::min<std::size_t>(bytes.size() - off, 1u << 30);
    c = ::crc32(c, bytes.data() + off, static_cast<uInt>(n));
    off += n;
  }
  return static_cast<std::uint32_t>(c);
}

std::vector<msg::WeightsChunk> chunk_weights(const std::string& model, std::uint64_t version, const std::string& blob) {
  require(!model.empty() && model.size() <= 64, "weights: model name must have 1-64 characters");
  const std::size_t C = msg::kWeightsChunkBytes;
  const std::size_t count = std::max<std::size_t>(1, (blob.size() + C - 1) / C);
  const std::uint32_t crc = crc32({reinterpret_cast<const std::uint8_t*>(blob.data()), blob.size()});
  std::vector<msg::WeightsChunk> chunks(count);
  for (std::size_t i = 0; i < count; ++i) {
    msg::WeightsChunk& c = chunks[i];
    c.model(model);
    c.version(version);
    c.chunk_index(static_cast<std::uint32_t>(i));
    c.chunk_count(static_cast<std::uint32_t>(count));
    c.total_bytes(blob.size());
    c.crc32(crc);
    const std::size_t begin = i * C, end = std::min(blob.size(), begin + C);
    c.data().assign(blob.begin() + static_cast<std::ptrdiff_t>(begin), blob.begin() + static_cast<std::ptrdiff_t>(end));
  }
  return chunks;
}

std::uint64_t WeightsAssembler::delivered_version(const std::string& model) const {
  const auto it = delivered_.find(model);
  return it == delivered_.end() ? 0 : it->second;
}

std::optional<WeightsBlob> WeightsAssembler::add(const msg::WeightsChunk& c, std::string* note) {
  auto say = [&](std::string s) {
    if (note != nullptr) *note = std::move(s);
  };
  say("");
  const std::string model = c.model().to_string();
  const std::string tag = "weights '" + model + "' v" + std::to_string(c.version());
  const std::size_t C = msg::kWeightsChunkBytes;
  if (model.empty() || c.chunk_count() == 0 || c.chunk_index() >= c.chunk_count() ||
      c.total_bytes() > kMaxBlobBytes ||
      std::max<std::uint64_t>(1, (c.total_bytes() + C - 1) / C) != c.chunk_count()) {
    say(tag + ": malformed chunk " + std::to_string(c.chunk_index()) + "/" + std::to_string(c.chunk_count()) +
        " of " + std::to_string(c.total_bytes()) + " bytes");
    return std::nullopt;
  }
  const std::uint64_t begin = static_cast<std::uint64_t>(c.chunk_index()) * C;
  const std::uint64_t expect = std::min<std::uint64_t>(C, c.total_bytes() - std::min(begin, c.total_bytes()));
  if (c.data().size() != expect) {
    say(tag + ": chunk " + std::to_string(c.chunk_index()) + " has " + std::to_string(c.data().size()) +
        " bytes, expected " + std::to_string(expect));
    return std::nullopt;
  }
  if (c.version() <= delivered_version(model)) return std::nullopt;  // old: a transient-local replay
  Partial& p = partial_[model];
  if (p.count != 0 && c.version() < p.version) return std::nullopt;  // older than the one in flight
  if (p.count != 0 && c.version() > p.version) {
    say("weights '" + model + "' v" + std::to_string(p.version) + ": dropped incomplete (" +
        std::to_string(p.received) + "/" + std::to_string(p.count) + " chunks), v" + std::to_string(c.version()) +
        " arriving");
    p = Partial{};
  }
  if (p.count == 0) {
    p.version = c.version();
    p.total = c.total_bytes();
    p.count = c.chunk_count();
    p.crc = c.crc32();
    p.have.assign(p.count, false);
    p.bytes.assign(p.total, '\0');
  } else if (p.total != c.total_bytes() || p.count != c.chunk_count() || p.crc != c.crc32()) {
    say(tag + ": chunk " + std::to_string(c.chunk_index()) + " disagrees with the others on size or crc; dropped");
    p = Partial{};
    return std::nullopt;
  }
  if (p.have[c.chunk_index()]) return std::nullopt;  // duplicate
  p.have[c.chunk_index()] = true;
  ++p.received;
  if (!c.data().empty()) std::memcpy(p.bytes.data() + begin, c.data().data(), c.data().size());
  if (p.received < p.count) return std::nullopt;
  WeightsBlob blob{model, p.version, std::move(p.bytes)};
  const std::uint32_t crc = crc32({reinterpret_cast<const std::uint8_t*>(blob.bytes.data()), blob.bytes.size()});
  const std::uint32_t want = p.crc;
  p = Partial{};
  if (crc != want) {
    say(tag + ": crc32 mismatch after reassembly; dropped");
    return std::nullopt;
  }
  delivered_[blob.model] = blob.version;
  return blob;
}

}  // namespace ans::worker::wire
