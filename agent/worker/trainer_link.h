#pragma once
// A learning worker's link to the trainer (`ans trainer`, docs/LEARNING.md "Trainer"): publishes the samples of
// agent/learned/samples.h (idl/rollout.idl) and receives versioned network weights (idl/weights.idl, chunked).
// Plain C++ header, no LibTorch, no Fast DDS (pimpl).
//
// Never blocks the worker: the sample writers are RELIABLE with a bounded KEEP_ALL history and no blocking
// (dds/qos/ans_profiles.xml, ans_rollout_writer); when the trainer is slow, stopped or absent-but-matched, write()
// fails at once and the message is counted as dropped. Without a trainer nothing is sent (no matched reader).
// Own participant, UDP only (no SHM, no data-sharing): with Fast DDS 2.9 SHM a stopped reader stalls its writers
// (docs/DDS.md "Transports"), and a worker must not stall when the trainer is SIGSTOPped.
#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <string>

#include "agent/learned/samples.h"
#include "dds/config.h"

namespace ans::worker {

struct TrainerLinkStats {
  std::uint64_t step_messages = 0, steps_sent = 0, steps_dropped = 0;  // samples in failed writes are dropped
  std::uint64_t globals_sent = 0, globals_dropped = 0;
  std::uint64_t episodes_sent = 0, episodes_dropped = 0;
  std::uint64_t weights_received = 0;  // complete blobs delivered to the callback
  std::uint64_t weights_rejected = 0;  // incomplete, superseded, malformed or crc-failed blobs / chunks
};

class TrainerLink {
 public:
  // Weights callback: the model name ("slam", "global", "local"), its version (strictly increasing per model) and
  // the whole blob (networks::weights_to_bytes format). Runs on the link's receiver thread, one call at a time.
  using WeightsCallback = std::function<void(const std::string& model, std::uint64_t version, std::string bytes)>;

  // Own participant on `config`'s domain (discovery server, security as given; SHM and data-sharing forced off).
  // Security identity: "worker". Throws ans::Error when the participant cannot be created.
  explicit TrainerLink(const dds::DdsConfig& config);
  ~TrainerLink();
  TrainerLink(const TrainerLink&) = delete;
  TrainerLink& operator=(const TrainerLink&) = delete;

  // Sends the samples (one message per 16); returns false when some were dropped (trainer behind) or are too big
  // for the wire bounds (logged once). Thread-safe.
  bool publish_steps(std::span<const learned::StepSample> samples);
  bool publish_globals(std::span<const learned::GlobalSample> samples);  // one message each
  bool publish_episode(const learned::EpisodeSummary& summary);

  // Sets the callback (replacing any earlier one). Chunks that arrived before are kept by DDS (transient-local
  // history) and assembled once a callback is set, so a worker may register late without missing the latest
  // version. Incomplete or older versions are dropped with a one-line log.
  void on_weights(WeightsCallback callback);

  // A trainer's sample readers have matched this link's writers.
  bool trainer_present() const;
  TrainerLinkStats stats() const;
  const std::string& id() const;  // this link's participant GUID prefix: the worker id the trainer sees

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace ans::worker
