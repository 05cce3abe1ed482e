#pragma once
// The wire form of trainer traffic, shared by TrainerLink (workers) and the trainer's intake: topic names,
// conversions between agent/learned/samples.h and idl/rollout.idl with validation, weight blob chunking and
// reassembly (idl/weights.idl). Includes generated Fast DDS types: include only from .cpp files.
#include <cstdint>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "agent/learned/samples.h"
#include "idl/rollout.h"
#include "idl/weights.h"

namespace ans::worker::wire {

inline constexpr const char* kStepsTopic = "ans_rollout_steps";        // StepSamples, worker -> trainer
inline constexpr const char* kGlobalsTopic = "ans_rollout_globals";    // GlobalSampleMsg, worker -> trainer
inline constexpr const char* kEpisodesTopic = "ans_rollout_episodes";  // EpisodeSummaryMsg, worker -> trainer
inline constexpr const char* kRolloutWriter = "ans_rollout_writer";
inline constexpr const char* kRolloutReader = "ans_rollout_reader";

// learned -> wire. Throws ans::Error when a buffer exceeds the IDL bounds (a programming error of the sender).
void to_msg(const learned::StepSample& s, msg::StepSampleMsg& out);
void to_msg(const learned::GlobalSample& s, msg::GlobalSampleMsg& out);
void to_msg(const learned::EpisodeSummary& s, msg::EpisodeSummaryMsg& out);

// wire -> learned. Returns the reason (one line) when the message is malformed: sizes that disagree with the
// declared frame side / vision range / G, out-of-range actions or bins, non-finite numbers.
std::optional<std::string> from_msg(const msg::StepSampleMsg& m, learned::StepSample& out);
std::optional<std::string> from_msg(const msg::GlobalSampleMsg& m, learned::GlobalSample& out);
std::optional<std::string> from_msg(const msg::EpisodeSummaryMsg& m, learned::EpisodeSummary& out);

// Bytes of a message's payload (for the message-size table in docs/BENCHMARKS.md).
std::size_t payload_bytes(const msg::StepSampleMsg& m);
std::size_t payload_bytes(const msg::GlobalSampleMsg& m);

std::uint32_t crc32(std::span<const std::uint8_t> bytes);

// A blob in chunks of kWeightsChunkBytes (the last shorter); an empty blob is one empty chunk.
std::vector<msg::WeightsChunk> chunk_weights(const std::string& model, std::uint64_t version, const std::string& blob);

struct WeightsBlob {
  std::string model;
  std::uint64_t version = 0;
  std::string bytes;
};

// Reassembles chunks by (model, version). One version in flight per model: a newer version's chunk drops the
// incomplete older one; chunks of versions older than the one in flight or already delivered are ignored.
class WeightsAssembler {
 public:
  static constexpr std::uint64_t kMaxBlobBytes = 1ull << 30;
  // A complete, crc-checked blob, or nullopt. `note` gets a one-line reason whenever something is dropped or
  // rejected (empty otherwise).
  std::optional<WeightsBlob> add(const msg::WeightsChunk& chunk, std::string* note = nullptr);
  std::uint64_t delivered_version(const std::string& model) const;  // 0 when none

 private:
  struct Partial {
    std::uint64_t version = 0, total = 0;
    std::uint32_t count = 0, crc = 0, received = 0;
    std::vector<bool> have;
    std::string bytes;
  };
  std::map<std::string, Partial> partial_;
  std::map<std::string, std::uint64_t> delivered_;
};

}  // namespace ans::worker::wire
