#pragma once
// Turning the workers' sample streams into training data (plain C++, no LibTorch, no DDS). A stream is one
// (worker, env) slot; samples of a stream arrive in order (one DDS writer per worker, reliable) but may have gaps
// (a worker dropped a message while the trainer was behind) and episodes follow each other.
// - SLAM pairs: consecutive StepSamples of one episode (step k-1, step k, both with supervision for the current).
//   A gap or a new episode breaks the pair, not the stream: the next consecutive pair pairs again.
// - Local-policy sequences: `T` consecutive steps with an expert action, in order; the trainer carries its own GRU
//   state per stream from one sequence to the next (`reset` says when it must start from zeros).
// - PPO columns: `T` consecutive global decisions of a stream (across episodes: `done` masks the return), plus the
//   state after them for the bootstrap value.
#include <compare>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "agent/learned/samples.h"

namespace ans::trainer {

// The near V x V part of a 2 x Vs x Vs ground-truth projection (bit-packed, LSB first, server/nav/projection.h
// layout: row 0 farthest, the agent at the bottom centre): rows Vs - V .. Vs - 1, columns (Vs - V) / 2 onward.
// At the same cell size this is exactly the V-cell projection, so a worker may send the server's V = 64 ground
// truth to a V = 32 (tiny) trainer. Requires V <= Vs, Vs - V even and bits.size() * 8 == 2 Vs Vs.
std::vector<std::uint8_t> crop_projection_bits(const std::vector<std::uint8_t>& bits, int Vs, int V);

struct StreamKey {
  std::string worker;  // sender participant (GUID prefix)
  std::uint32_t env = 0;
  auto operator<=>(const StreamKey&) const = default;
};

struct LocalSequence {
  StreamKey key;
  bool reset = true;  // starts an episode or follows a break: GRU state from zeros, first mask 0
  std::vector<learned::StepSample> steps;  // T, consecutive, each with expert_action >= 0
};

struct StreamStats {
  std::uint64_t steps = 0, pairs = 0, pair_breaks = 0;  // breaks: a gap inside an episode
  std::uint64_t sequences = 0, sequences_dropped = 0;
};

class StepStreams {
 public:
  // on_pair(prev, curr): curr.has_supervision, same episode, curr.step == prev.step + 1.
  using PairFn = std::function<void(const learned::StepSample& prev, const learned::StepSample& curr)>;
  StepStreams(int sequence_length, std::size_t max_queued_sequences, std::size_t max_streams = 4096);

  void add(const std::string& worker, learned::StepSample sample, const PairFn& on_pair);

  // Streams with at least one complete sequence, and whether some stream has two or more queued (then the caller
  // must update before that stream's next sequence can use the new GRU state).
  std::size_t ready_streams() const { return queued_.size(); }
  bool backlog() const;
  // The oldest queued sequence of up to `max` distinct streams (oldest streams first).
  std::vector<LocalSequence> take(std::size_t max);
  const StreamStats& stats() const { return stats_; }

 private:
  struct Stream {
    bool has_last = false;
    learned::StepSample last;  // the previous step (for pairing)
    std::vector<learned::StepSample> run;  // current imitation run (< T)
    bool run_reset = true;
    std::uint64_t touched = 0;
  };
  void evict_if_needed();
  int T_;
  std::size_t max_queued_, max_streams_, total_queued_ = 0;
  std::uint64_t clock_ = 0;
  std::map<StreamKey, Stream> streams_;
  std::map<StreamKey, std::deque<LocalSequence>> queued_;
  StreamStats stats_;
};

struct PpoColumn {
  StreamKey key;
  std::vector<learned::GlobalSample> steps;      // T decisions; masks[t + 1] = !steps[t].done
  std::optional<learned::GlobalSample> bootstrap;  // the state after the last decision (none when it ended an episode)
  std::uint64_t min_version = 0;                 // oldest weights that acted in the column
};

struct ColumnStats {
  std::uint64_t decisions = 0, columns = 0, breaks = 0;
};

class GlobalColumns {
 public:
  GlobalColumns(int steps, std::size_t max_streams = 4096);
  // Returns a column when this sample completes one.
  std::optional<PpoColumn> add(const std::string& worker, learned::GlobalSample sample);
  const ColumnStats& stats() const { return stats_; }

 private:
  struct Partial {
    std::vector<learned::GlobalSample> samples;
    std::uint64_t touched = 0;
  };
  int T_;
  std::size_t max_streams_;
  std::uint64_t clock_ = 0;
  std::map<StreamKey, Partial> partial_;
  ColumnStats stats_;
};

}  // namespace ans::trainer
