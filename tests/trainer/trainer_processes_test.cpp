// Learning over DDS end to end with the real processes (domain 160): `ans server` on a generated scene,
// `ans agent --policy ans --arch tiny --train` and `ans trainer --arch tiny`. The trainer's SLAM loss falls on the
// worker's rendered frames, its broadcast weights reach the worker (which logs the version it runs), and the run
// folder holds the checkpoint, the exported weights, the metrics and the report.
#include <gtest/gtest.h>
#include <signal.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "tests/eval/processes.h"

namespace ans {
namespace {
namespace fs = std::filesystem;

// The command with stderr (ans::log) merged into the stdout the test reads; `exec` keeps signals for `ans`.
test::ChildProcess ans_process(const std::string& args) {
  return test::ChildProcess({"/bin/sh", "-c", "exec " + std::string(ANS_BIN) + " " + args + " 2>&1"});
}

// "... weights slam v12 received" -> 12.
std::uint64_t version_in(const std::string& line) {
  const auto at = line.find("slam v");
  return at == std::string::npos ? 0 : std::stoull(line.substr(at + 6));
}

TEST(TrainerProcesses, WorkerSamplesTrainTheTrainerAndItsWeightsReachTheWorker) {
  test::TempDir tmp("ans-trainer-processes");
  const fs::path split = test::make_split(ANS_BIN, tmp.path, 1);
  ASSERT_FALSE(split.empty());
  const fs::path run = tmp.path / "run";
  const std::string domain = " --domain 160";

  test::ChildProcess server = ans_process("--log-level warn server --scenes " + split.string() +
                                          " --envs 2 --seed 1 --max-steps 60 --threads 1" + domain);
  ASSERT_NE(test::line_starting(server, "server "), "");
  // Two SLAM updates per env step received (credit capped at 400), so the loss moves within the test's seconds.
  test::ChildProcess trainer = ans_process(
      "--log-level warn trainer --arch tiny --threads 1 --run " + run.string() +
      " --slam-updates 2 --slam-per-steps 1 --max-credit 400 --slam-min-samples 16 --slam-batch 16"
      " --broadcast-every 20 --broadcast-every-s 2 --metrics-every-s 1 --ppo-envs 2 --ppo-steps 2" + domain);
  ASSERT_NE(test::line_starting(trainer, "trainer ready"), "");

  test::ChildProcess worker = ans_process("--log-level info agent --policy ans --arch tiny --train --envs 2 "
                                          "--steps 60 --episodes 12 --map-size 320 --threads 1 --seed 3" + domain);
  // The worker logs every blob it applies; the first is the trainer's start-up broadcast (v1), later ones are
  // trained weights.
  std::uint64_t newest = 0;
  std::string summary;
  for (std::string l = worker.line(); !l.empty(); l = worker.line()) {
    if (l.find("agent: weights slam v") != std::string::npos) newest = std::max(newest, version_in(l));
    if (l.rfind("agent ", 0) == 0 && l.find(" episodes, ") != std::string::npos) summary = l;
  }
  EXPECT_EQ(worker.wait(), 0);
  EXPECT_NE(summary.find(": 12 episodes"), std::string::npos) << summary;
  EXPECT_GE(newest, 2u) << "no trained weights reached the worker";

  // The trainer still holds SLAM credit for the steps it received: let it spend some before stopping it.
  std::this_thread::sleep_for(std::chrono::seconds(8));
  EXPECT_EQ(trainer.stop(SIGTERM), 0);
  EXPECT_EQ(server.stop(SIGTERM), 0);
  for (const char* f : {"checkpoint/checkpoint.pt", "report.html", "metrics.csv", "slam.pt", "global.pt", "local.pt"})
    EXPECT_TRUE(fs::exists(run / f)) << f;

  std::vector<double> losses;
  double env_steps = 0, bytes = 0;
  std::ifstream in(run / "metrics.jsonl");
  for (std::string line; std::getline(in, line);) {
    const auto j = nlohmann::json::parse(line);
    // The mapper's losses (BCE obstacle + explored): the pose term (10000 x MSE) is noisy over a few updates.
    if (j.contains("slam_obstacle_loss") && j["slam_obstacle_loss"].is_number())
      losses.push_back(j["slam_obstacle_loss"].get<double>() + j["slam_explored_loss"].get<double>());
    env_steps = std::max(env_steps, j.value("env_steps", 0.0));
    bytes = std::max(bytes, j.value("bytes_received", 0.0));
  }
  EXPECT_GE(env_steps, 600.0);  // 12 episodes x 61 frames; the link drops nothing while the trainer keeps up
  EXPECT_GT(bytes / env_steps, 64 * 64 * 3) << "a step sample carries at least its tiny frame";
  ASSERT_GE(losses.size(), 3u);
  std::ostringstream series;
  for (double l : losses) series << ' ' << l;
  EXPECT_LT(losses.back(), 0.8 * losses.front()) << "map losses per record:" << series.str();
}

}  // namespace
}  // namespace ans
