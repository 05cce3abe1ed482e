// Checkpoints under faults (issue 12): a trainer killed while writing its checkpoint resumes from the last complete
// one; a full disk or a read-only run folder gives one clear error and leaves the previous checkpoint loadable.
// The kill test runs tests/trainer/checkpoint_writer, which saves a ~37 MB checkpoint over and over.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/mount.h>

#include <chrono>
#include <filesystem>
#include <random>
#include <string>
#include <thread>

#include "common/error.h"
#include "tests/eval/processes.h"
#include "tests/trainer/checkpoint_writer.h"
#include "tests/trainer/samples.h"
#include "trainer/learner.h"

namespace ans::trainer {
namespace {
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

std::uint64_t saved_steps(const std::string& line) {
  return line.rfind("saved ", 0) == 0 ? std::stoull(line.substr(6)) : 0;
}

// What a resumed trainer finds must be one whole checkpoint: the counters and the memory of the same save (each
// save adds one step, which pairs with the previous one).
void expect_consistent(const fs::path& dir, std::uint64_t last_printed, const std::string& round) {
  Learner l(test::checkpoint_writer_config());
  ASSERT_NO_THROW(l.load(dir)) << round;
  const std::uint64_t steps = l.counters().steps;
  // The kill may come after a save completed and before its line was printed.
  EXPECT_TRUE(steps == last_printed || steps == last_printed + 1) << round << ": steps " << steps << ", printed "
                                                                  << last_printed;
  EXPECT_EQ(l.memory().size(), steps - 1) << round << ": memory and counters of different saves";
}

TEST(CheckpointFaults, KillDuringSaveResumesFromTheLastCompleteCheckpoint) {
  test::TempDir tmp("ans-ckpt-kill");
  const fs::path dir = tmp.path / "checkpoint";
  std::mt19937 rng(7);
  int partial_left = 0;
  for (int round = 0; round < 8; ++round) {
    test::ChildProcess writer({ANS_CHECKPOINT_WRITER, dir.string()});
    ASSERT_EQ(writer.line(), "ready");
    // Two complete saves, timing the second: the kill then falls at a random point of a later one.
    std::uint64_t printed = saved_steps(writer.line());
    ASSERT_GT(printed, 0u);
    const auto t0 = Clock::now();
    printed = saved_steps(writer.line());
    ASSERT_GT(printed, 0u);
    const auto save_us = std::chrono::duration_cast<std::chrono::microseconds>(Clock::now() - t0).count();
    std::this_thread::sleep_for(
        std::chrono::microseconds(std::uniform_int_distribution<long>(0, std::max<long>(save_us, 1))(rng)));
    writer.stop(SIGKILL);
    for (std::string l = writer.line(); !l.empty(); l = writer.line()) printed = std::max(printed, saved_steps(l));
    if (fs::exists(dir.string() + ".new")) ++partial_left;
    expect_consistent(dir, printed, "round " + std::to_string(round));
  }
  // Evidence that the kills hit writes in progress, not only the gaps between saves.
  EXPECT_GT(partial_left, 0) << "no kill landed inside a save";
}

// A save killed between its two renames leaves only DIR.old: load takes it, and the next save cleans up.
TEST(CheckpointFaults, LoadFallsBackToThePreviousCheckpointBetweenRenames) {
  test::TempDir tmp("ans-ckpt-rename");
  const fs::path dir = tmp.path / "checkpoint";
  TrainerConfig c = test::checkpoint_writer_config();
  Learner a(c);
  for (int k = 0; k < 5; ++k) a.add_step("w", test::step_sample(0, 1, k));
  a.save(dir);
  fs::rename(dir, dir.string() + ".old");
  fs::create_directories(dir.string() + ".new");  // a partial next one
  EXPECT_TRUE(Learner::checkpoint_exists(dir));
  Learner b(c);
  b.load(dir);
  EXPECT_EQ(b.counters().steps, 5u);
  EXPECT_EQ(b.memory().size(), 4u);
  b.add_step("w", test::step_sample(0, 1, 5));
  b.save(dir);
  EXPECT_FALSE(fs::exists(dir.string() + ".old"));
  EXPECT_FALSE(fs::exists(dir.string() + ".new"));
  Learner d(c);
  d.load(dir);
  EXPECT_EQ(d.counters().steps, 6u);
}

// A small tmpfs stands for a full disk, then is remounted read-only. Needs root (CI runs as root); skipped
// elsewhere.
TEST(CheckpointFaults, FullDiskAndReadOnlyFolderGiveOneErrorAndKeepThePreviousCheckpoint) {
  test::TempDir tmp("ans-ckpt-disk");
  const fs::path disk = tmp.path / "disk";
  fs::create_directories(disk);
  if (::mount("tmpfs", disk.c_str(), "tmpfs", 0, "size=4m") != 0) GTEST_SKIP() << "cannot mount a tmpfs here";
  struct Unmount {
    fs::path p;
    ~Unmount() { ::umount2(p.c_str(), MNT_DETACH); }
  } unmount{disk};
  const fs::path dir = disk / "run" / "checkpoint";
  TrainerConfig c = test::checkpoint_writer_config();
  Learner l(c);
  for (int k = 0; k < 3; ++k) l.add_step("w", test::step_sample(0, 1, k));
  ASSERT_NO_THROW(l.save(dir));  // small: fits
  for (int k = 3; k < 400; ++k) l.add_step("w", test::step_sample(0, 1, k));  // ~10 MB of raw samples
  auto expect_error = [&](const std::string& what) {
    try {
      l.save(dir);
      ADD_FAILURE() << what << ": no error";
    } catch (const Error& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find(dir.string()), std::string::npos) << what << ": " << msg;
      EXPECT_EQ(msg.find('\n'), std::string::npos) << what << ": not one line: " << msg;
    }
    EXPECT_FALSE(fs::exists(dir.string() + ".new")) << what << ": partial checkpoint left behind";
    Learner back(c);
    ASSERT_NO_THROW(back.load(dir)) << what;
    EXPECT_EQ(back.counters().steps, 3u) << what;
    EXPECT_EQ(back.memory().size(), 2u) << what;
  };
  expect_error("full disk");
  ASSERT_EQ(::mount(nullptr, disk.c_str(), nullptr, MS_REMOUNT | MS_RDONLY, nullptr), 0);
  expect_error("read-only folder");
}

}  // namespace
}  // namespace ans::trainer
