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

// The global-policy training mode (issue 31): workers send only their global decisions (no frames, no supervision)
// and the trainer runs PPO alone. Its critic learns the decisions' returns (the value loss falls), and nothing else
// trains or arrives.
TEST(TrainerProcesses, TheGlobalModeTrainsPpoOnDecisionsAlone) {
  test::TempDir tmp("ans-trainer-global-mode");
  const fs::path split = test::make_split(ANS_BIN, tmp.path, 1);
  ASSERT_FALSE(split.empty());
  const fs::path run = tmp.path / "run";
  const std::string domain = " --domain 161";
  test::ChildProcess server = ans_process("--log-level warn server --scenes " + split.string() +
                                          " --envs 2 --seed 1 --max-steps 100 --threads 1" + domain);
  ASSERT_NE(test::line_starting(server, "server "), "");
  test::ChildProcess trainer = ans_process("--log-level warn trainer --arch tiny --threads 1 --run " + run.string() +
                                           " --train-mode global --ppo-envs 2 --ppo-steps 4 --ppo-lr 1e-3"
                                           " --broadcast-every-s 1 --metrics-every-s 0.5" + domain);
  ASSERT_NE(test::line_starting(trainer, "trainer ready"), "");
  test::ChildProcess worker =
      ans_process("--log-level info agent --policy ans --arch tiny --train --train-mode global --envs 2 --steps 100 "
                  "--episodes 60 --map-size 320 --threads 1 --seed 3" + domain);
  std::string link;
  for (std::string l = worker.line(); !l.empty(); l = worker.line())
    if (l.rfind("trainer link: ", 0) == 0) link = l;
  EXPECT_EQ(worker.wait(), 0);
  EXPECT_NE(link.find("trainer link: 0 step samples sent"), std::string::npos) << link;
  std::this_thread::sleep_for(std::chrono::seconds(3));  // the last columns' update
  EXPECT_EQ(trainer.stop(SIGTERM), 0);
  EXPECT_EQ(server.stop(SIGTERM), 0);

  std::vector<double> value_losses;
  double env_steps = -1, slam = -1, local = -1, ppo = 0;
  std::ifstream in(run / "metrics.jsonl");
  for (std::string line; std::getline(in, line);) {
    const auto j = nlohmann::json::parse(line);
    if (j.contains("ppo_value_loss") && j["ppo_value_loss"].is_number())
      value_losses.push_back(j["ppo_value_loss"].get<double>());
    env_steps = std::max(env_steps, j.value("env_steps", 0.0));
    slam = std::max(slam, j.value("slam_updates", 0.0));
    local = std::max(local, j.value("local_updates", 0.0));
    ppo = std::max(ppo, j.value("ppo_updates", 0.0));
  }
  EXPECT_EQ(env_steps, 0.0) << "step samples arrived";
  EXPECT_EQ(slam, 0.0);
  EXPECT_EQ(local, 0.0);
  // 60 episodes x 4 decisions (steps 0, 25, 50, 75) in columns of 4, two columns an update: up to 30.
  EXPECT_GE(ppo, 6.0);  // fewer when columns go stale (acted before more than 2 policy changes)
  ASSERT_GE(value_losses.size(), 4u);
  std::ostringstream series;
  for (double l : value_losses) series << ' ' << l;
  const double first = value_losses.front();
  const double last = 0.5 * (value_losses[value_losses.size() - 1] + value_losses[value_losses.size() - 2]);
  EXPECT_LT(last, 0.5 * first) << "PPO value losses per record:" << series.str();
  std::printf("%g PPO updates, value losses per record:%s\n", ppo, series.str().c_str());
}

}  // namespace
}  // namespace ans
