#pragma once
// The trainer's sample intake: DDS readers of the three rollout topics and one thread that takes every message as
// it arrives, validates it (agent/worker/trainer_wire.h) and queues it in bounded, thread-safe queues. The reader
// histories therefore never fill, and when the training thread falls behind, the queues drop the newest samples
// and count them (a worker is never made to wait). Plain C++ header (pimpl, no Fast DDS types).
#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "agent/learned/samples.h"

namespace ans::dds {
class Participant;
}

namespace ans::trainer {

struct IntakeConfig {
  std::size_t max_steps = 4096;     // queued StepSamples (~50 KB each at 128 x 128)
  std::size_t max_globals = 256;    // queued GlobalSamples (460 KB each at G = 240)
  std::size_t max_episodes = 1024;
  void validate() const;
};

template <typename T>
struct FromWorker {
  std::string worker;  // sender participant GUID prefix
  T sample;
};

struct IntakeStats {
  std::uint64_t step_messages = 0, steps = 0, globals = 0, episodes = 0;
  std::uint64_t rejected = 0;                 // malformed messages / samples
  std::uint64_t queue_dropped = 0;            // samples dropped because a queue was full
  std::uint64_t lost_messages = 0;            // gaps in a sender's sequence numbers (the worker dropped them)
  std::uint64_t bytes = 0;                    // payload bytes received
  std::size_t workers = 0;                    // senders seen
  std::string last_reject;                    // the latest reason
};

class SampleIntake {
 public:
  SampleIntake(dds::Participant& participant, const IntakeConfig& config);
  ~SampleIntake();
  SampleIntake(const SampleIntake&) = delete;
  SampleIntake& operator=(const SampleIntake&) = delete;

  // Moves everything queued into the vectors (appends). Returns the number of samples moved.
  std::size_t drain(std::vector<FromWorker<learned::StepSample>>& steps,
                    std::vector<FromWorker<learned::GlobalSample>>& globals,
                    std::vector<FromWorker<learned::EpisodeSummary>>& episodes);
  // Waits until something is queued or the timeout passes.
  void wait(std::chrono::milliseconds timeout);
  IntakeStats stats() const;
  int matched_workers() const;  // writers matched on the step topic

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace ans::trainer
