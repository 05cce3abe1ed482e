// Helper process for the checkpoint fault tests (checkpoint_fault_test.cpp): a tiny-arch Learner holding ~37 MB
// of raw SLAM samples saves DIR over and over, one more step sample each time, and prints "saved N" (N = the
// steps in that checkpoint) after each complete save, so a kill -9 lands mid-write most of the time.
// Usage: checkpoint_writer DIR. Prints "ready" before the first save.
#include <cstdio>
#include <exception>

#include "tests/trainer/checkpoint_writer.h"
#include "tests/trainer/samples.h"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: checkpoint_writer DIR\n");
    return 2;
  }
  try {
    ans::trainer::Learner learner(ans::test::checkpoint_writer_config());
    int step = 0;
    for (; step < 1500; ++step) learner.add_step("w", ans::test::step_sample(0, 1, step));
    std::printf("ready\n");
    std::fflush(stdout);
    for (;; ++step) {
      learner.add_step("w", ans::test::step_sample(0, 1, step));
      learner.save(argv[1]);
      std::printf("saved %llu\n", static_cast<unsigned long long>(learner.counters().steps));
      std::fflush(stdout);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "checkpoint_writer: %s\n", e.what());
    return 1;
  }
}
