#pragma once
// The trainer's learning state: the three networks, their optimisers, the SLAM memory, the sample streams and the
// schedule (docs/LEARNING.md "Trainer"). Single-threaded: the trainer's main thread feeds it samples and asks it to
// train. Plain C++ header (pimpl); LibTorch lives in learner.cpp.
//
// Schedule, as the reference but as ratios of what arrives (workers are never waited for):
// - SLAM: every env step received earns slam_updates / slam_per_steps updates of batch `slam.batch` (10 per 72
//   steps); credit above max_credit is dropped and counted, so a slow trainer trains less, never later.
// - Local policy: one imitation update per `local_batch` streams with a complete T-step sequence (or earlier when a
//   stream has two waiting, since its next sequence needs the GRU state this update produces).
// - Global policy: one PPO update per `ppo_envs` complete columns of `ppo_steps` decisions. Columns acted before
//   more than `max_staleness` changes of the global policy (PPO updates that reached a broadcast; SLAM and local
//   updates bump the shared version without changing it) are dropped: PPO's ratio
//   pi_new / pi_old uses the acting policy's log-probs, which the worker computed with its (older) weights; a
//   column far off-policy makes the clipped ratio meaningless (it clips everything or nothing).
// - Order: a due PPO update first; when an imitation and a SLAM update are both due (the trainer is behind), they
//   alternate, so neither takes every turn.
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "agent/learned/samples.h"
#include "agent/networks/arch.h"
#include "trainer/slam_memory.h"

namespace ans::trainer {

class GradientSync;  // trainer/gradient_sync.h

struct TrainerConfig {
  std::string arch = "small";     // paper | small | tiny (networks::Arch::by_name)
  std::uint64_t seed = 1;
  SlamMemoryConfig memory;        // frame_size / vision_range are taken from the arch
  // Depth: the maps are the workers' depth projections and only the pose estimator trains (networks/arch.h);
  // the memory then keeps no frames. Written to exported weights and checkpoints (slam.json).
  networks::MapperInput mapper_input = networks::MapperInput::Rgb;
  double slam_lr = 1e-4;
  double obstacle_pos_weight = 1.0;  // positive-cell weight of the obstacle BCE; 1 = the reference (slam_update.h)
  int slam_batch = 72;
  double slam_updates = 10, slam_per_steps = 72;  // SLAM updates per env steps received
  double max_credit = 20;         // updates of credit kept at most
  int slam_min_samples = 72;      // no SLAM update before the memory holds this many
  int local_steps = 5;            // T of the imitation sequences
  int local_batch = 8;            // sequences (distinct streams) per imitation update
  std::size_t local_queue = 256;  // sequences waiting at most
  double local_lr = 1e-4;
  int ppo_steps = 40;             // decisions per column (one 1000-step episode, a goal every 25 steps)
  int ppo_envs = 4;               // columns per PPO update
  int max_staleness = 2;          // global-policy changes
  double ppo_lr = 2.5e-5;
  int ppo_epochs = 4;
  int heldout_every = 50;         // every k-th SLAM pair goes to the held-out set instead of the memory
  std::size_t heldout_max = 72;   // held-out pairs kept (newest)
  bool train_slam = true, train_local = true, train_global = true;
  void validate() const;          // throws ans::Error naming the option
};

struct LearnerCounters {
  std::uint64_t steps = 0, globals = 0, episodes = 0, rejected = 0;
  std::uint64_t slam_updates = 0, local_updates = 0, ppo_updates = 0;
  std::uint64_t slam_pairs = 0, heldout_pairs = 0, pair_breaks = 0;
  std::uint64_t columns = 0, columns_stale = 0, column_breaks = 0, sequences_dropped = 0;
  double credit = 0, credit_dropped = 0;
  std::uint64_t version = 0;      // weights version of the last broadcast
  std::uint64_t frames_trained = 0;  // samples through a SLAM, local or PPO update
};

// What one trainer could train now. The ranks of a data-parallel run sum theirs and all choose the same update
// from the sums (Learner::choose), so they run it together.
struct LearnerDue {
  double ppo_columns = 0;    // complete, fresh columns
  double local_streams = 0;  // streams with a complete sequence
  double local_backlog = 0;  // 1: some stream has two queued
  double slam_credit = 0;    // SLAM updates earned
  double slam_ready = 0;     // 1: the memory holds slam_min_samples
};

class Learner {
 public:
  explicit Learner(const TrainerConfig& config);
  ~Learner();
  Learner(const Learner&) = delete;
  Learner& operator=(const Learner&) = delete;

  // Samples from a worker (its participant id). A sample that does not fit the arch is rejected with the reason.
  std::optional<std::string> add_step(const std::string& worker, learned::StepSample sample);
  std::optional<std::string> add_global(const std::string& worker, learned::GlobalSample sample);
  void add_episode(const std::string& worker, const learned::EpisodeSummary& summary);

  // Runs one update if one is due: "ppo", "local", "slam", or "" when nothing is. Equals
  // train(choose(due(), 1)).
  std::string train_once();

  // Data-parallel runs (trainer/distributed/, docs/LEARNING.md "Data-parallel trainers"):
  // - due(): this rank's state (drops stale columns first); the ranks sum it;
  // - choose(sum, N): the update the schedule picks from the sum: PPO when the ranks hold ppo_envs columns
  //   together, SLAM when their mean credit is >= 1, local as train_once; "" when none;
  // - train(kind): this rank's share of that update (up to ppo_envs of its columns, local_batch of its streams, a
  //   batch of its memory), or none, taking part with weight 0; every rank counts the update.
  LearnerDue due();
  std::string choose(const LearnerDue& all_ranks, int world_size) const;
  void train(const std::string& kind);
  void set_gradient_sync(GradientSync* sync);  // nullptr: one process
  // The networks, optimisers and update counters as bytes: rank 0's go to the others at start, so every rank
  // starts equal whatever it initialised or resumed from.
  std::string shared_state() const;
  void adopt_shared_state(const std::string& bytes);
  // FNV-1a over the bytes of every parameter and buffer of the three networks: ranks compare theirs with rank 0's
  // at each broadcast (a divergence is a bug, named, not trained on).
  std::uint64_t weights_digest() const;

  // The three networks' blobs (networks::weights_to_bytes) under a new version (counters().version + 1).
  std::vector<std::pair<std::string, std::string>> next_weights();
  void export_weights(const std::filesystem::path& dir) const;  // slam.pt, global.pt, local.pt (save_weights)

  // Starts the networks from DIR/slam.pt, global.pt, local.pt (export_weights' files: a finished run or shipped
  // weights), before any update; optimisers and counters stay fresh. Throws ans::Error naming a missing or
  // mismatched file.
  void init_weights(const std::filesystem::path& dir);

  // Checkpoint: DIR/checkpoint.pt (networks, optimisers, counters, generators) + DIR/memory.bin (SLAM memory).
  // Partial streams (unpaired steps, incomplete sequences/columns, GRU states) are not kept: they restart.
  // The folder is replaced whole (written beside, then swapped): a kill at any point leaves a complete one.
  void save(const std::filesystem::path& dir, bool with_memory = true) const;
  void load(const std::filesystem::path& dir);
  static bool checkpoint_exists(const std::filesystem::path& dir);  // what load(dir) would find

  const LearnerCounters& counters() const;
  const SlamMemory& memory() const;
  // Metrics since the last call (losses averaged over the updates in between, held-out map scores, episode
  // metrics), then reset. Keys are stable: they name the CSV columns.
  std::vector<std::pair<std::string, double>> take_metrics();
  double network_seconds() const;  // time spent in network math (updates, evaluation, serialisation)
  const TrainerConfig& config() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace ans::trainer
