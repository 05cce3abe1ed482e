#pragma once
// The learner configuration checkpoint_writer (the helper process) and checkpoint_fault_test share: tiny arch,
// raw frames (64 x 64 x 3 x 2 = 24.6 KB a sample), nothing held out.
#include "trainer/learner.h"

namespace ans::test {

inline trainer::TrainerConfig checkpoint_writer_config() {
  trainer::TrainerConfig c;
  c.arch = "tiny";
  c.memory.codec = trainer::FrameCodec::Raw;
  c.memory.capacity = 4000;
  c.memory.max_bytes = 256ull << 20;
  c.heldout_every = 0;
  return c;
}

}  // namespace ans::test
