#pragma once
// Where the learned agent's training samples go (the trainer link in DDS workers, a recorder in tests). Plain C++.
#include <span>

#include "agent/learned/samples.h"

namespace ans::learned {

class SampleSink {
 public:
  virtual ~SampleSink() = default;
  // Once per observed round, on the agent's step thread: one StepSample per env observed in the round (step 0
  // included; expert_action = -1 on an episode's last frame) and the GlobalSamples whose outcome became known. The
  // spans (and the samples' buffers) are reused by the next round: copy what you keep.
  virtual void on_round(std::span<const StepSample> steps, std::span<const GlobalSample> globals) = 0;
  // Once per finished episode, before the round's on_round.
  virtual void on_episode(const EpisodeSummary& summary) = 0;
};

}  // namespace ans::learned
