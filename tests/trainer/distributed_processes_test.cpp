// Data-parallel `ans trainer` processes (domain 195, rendezvous on a loopback port picked free): two ranks train
// one worker's episodes between them and rank 0's weights reach the worker; one rank's stop stops both cleanly;
// a killed rank makes the other stop with a clear message and its checkpoint, and the run resumes with the same
// world size (only).
#include <gtest/gtest.h>
#include <signal.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "tests/eval/processes.h"
#include "tests/trainer/free_port.h"

namespace ans {
namespace {
namespace fs = std::filesystem;

test::ChildProcess ans_process(const std::string& args) {
  return test::ChildProcess({"/bin/sh", "-c", "exec " + std::string(ANS_BIN) + " " + args + " 2>&1"});
}

using test::free_port;

// Reads lines until one contains `what` (true) or EOF (false); everything read goes to `seen`.
bool read_until(test::ChildProcess& p, const std::string& what, std::string* seen = nullptr) {
  for (std::string l = p.line(); !l.empty(); l = p.line()) {
    if (seen) *seen += l + "\n";
    if (l.find(what) != std::string::npos) return true;
  }
  return false;
}

std::string rest(test::ChildProcess& p) {
  std::string all;
  for (std::string l = p.line(); !l.empty(); l = p.line()) all += l;  // long lines come in 255-byte pieces
  return all;
}

std::string rank_args(const fs::path& run, int rank, int world, int port, const std::string& extra = "") {
  return "--log-level info trainer --arch tiny --threads 1 --run " + run.string() + " --world-size " +
         std::to_string(world) + " --rank " + std::to_string(rank) + " --rendezvous 127.0.0.1:" +
         std::to_string(port) + " --domain 195 " + extra;
}

double last_value(const fs::path& jsonl, const std::string& key) {
  double v = 0;
  std::ifstream in(jsonl);
  for (std::string line; std::getline(in, line);) v = nlohmann::json::parse(line).value(key, v);
  return v;
}

TEST(DataParallelProcesses, TwoRanksShareAWorkersEpisodesAndRankZerosWeightsReachIt) {
  test::TempDir tmp("ans-dp-processes");
  const fs::path split = test::make_split(ANS_BIN, tmp.path, 1);
  ASSERT_FALSE(split.empty());
  const fs::path run = tmp.path / "run";
  const int port = free_port();
  test::ChildProcess server = ans_process("--log-level warn server --scenes " + split.string() +
                                          " --envs 2 --seed 1 --max-steps 60 --threads 1 --domain 195");
  ASSERT_NE(test::line_starting(server, "server "), "");
  const std::string learn =
      "--slam-updates 2 --slam-per-steps 1 --max-credit 400 --slam-min-samples 16 --slam-batch 16 --broadcast-every 20 "
      "--broadcast-every-s 2 --metrics-every-s 1 --ppo-envs 2 --ppo-steps 2";
  test::ChildProcess r0 = ans_process(rank_args(run, 0, 2, port, learn));
  test::ChildProcess r1 = ans_process(rank_args(run, 1, 2, port, learn));
  ASSERT_TRUE(read_until(r0, "rank 0 of 2 joined"));
  ASSERT_TRUE(read_until(r1, "rank 1 of 2 joined"));

  // 24 episodes of one worker's 2 envs, shared out by a hash of the episode: both ranks get some (all 24 on one
  // rank has odds 2^-23).
  test::ChildProcess worker = ans_process("--log-level info agent --policy ans --arch tiny --train --envs 2 "
                                          "--steps 30 --episodes 24 --map-size 320 --threads 1 --seed 3 --domain 195");
  std::uint64_t newest = 0;
  for (std::string l = worker.line(); !l.empty(); l = worker.line()) {
    const auto at = l.find("agent: weights slam v");
    if (at != std::string::npos) newest = std::max<std::uint64_t>(newest, std::stoull(l.substr(at + 21)));
  }
  EXPECT_EQ(worker.wait(), 0);
  EXPECT_GE(newest, 2u) << "no trained weights reached the worker";

  // Rank 1's stop stops rank 0 too, cleanly.
  EXPECT_EQ(r1.stop(SIGTERM), 0);
  std::string out0 = rest(r0);
  EXPECT_EQ(r0.wait(), 0) << out0;
  EXPECT_EQ(server.stop(SIGTERM), 0);

  for (const char* f : {"checkpoint/checkpoint.pt", "rank-1/checkpoint/checkpoint.pt", "report.html", "slam.pt",
                        "distributed.json"})
    EXPECT_TRUE(fs::exists(run / f)) << f;
  EXPECT_FALSE(fs::exists(run / "rank-1" / "slam.pt"));  // rank 0 alone exports
  const double s0 = last_value(run / "metrics.jsonl", "env_steps");
  const double s1 = last_value(run / "rank-1" / "metrics.jsonl", "env_steps");
  const double all = last_value(run / "metrics.jsonl", "env_steps_all_ranks");
  EXPECT_GE(s0 + s1, 700.0);  // 24 x 31 frames sent; none lost while the trainers keep up
  EXPECT_GT(s0, 0.0) << s0 << " / " << s1;
  EXPECT_GT(s1, 0.0) << s0 << " / " << s1;
  EXPECT_GE(all, 0.95 * (s0 + s1));
  // Both ranks ran the same updates.
  for (const char* k : {"slam_updates", "local_updates", "ppo_updates"})
    EXPECT_EQ(last_value(run / "metrics.jsonl", k), last_value(run / "rank-1" / "metrics.jsonl", k)) << k;
  EXPECT_GT(last_value(run / "metrics.jsonl", "slam_updates"), 0.0);
}

TEST(DataParallelProcesses, AKilledRankStopsTheOtherWithItsCheckpointAndTheRunResumes) {
  test::TempDir tmp("ans-dp-kill");
  const fs::path run = tmp.path / "run";
  {
    const int port = free_port();
    test::ChildProcess r0 = ans_process(rank_args(run, 0, 2, port));
    test::ChildProcess r1 = ans_process(rank_args(run, 1, 2, port));
    ASSERT_TRUE(read_until(r0, "rank 0 of 2 joined"));
    ASSERT_TRUE(read_until(r1, "rank 1 of 2 joined"));
    EXPECT_EQ(r1.stop(SIGKILL), 128 + SIGKILL);
    const std::string out = rest(r0);
    EXPECT_EQ(r0.wait(), 1) << out;
    EXPECT_NE(out.find("ans: error: trainer rank 0: "), std::string::npos) << out;
    EXPECT_NE(out.find("a rank died"), std::string::npos) << out;
    EXPECT_NE(out.find("restart every rank with --resume"), std::string::npos) << out;
    EXPECT_TRUE(fs::exists(run / "checkpoint" / "checkpoint.pt"));
  }
  {
    // Resume: rank 1 died before any checkpoint of its own and starts from rank 0's networks.
    const int port = free_port();
    test::ChildProcess r0 = ans_process(rank_args(run, 0, 2, port, "--resume"));
    test::ChildProcess r1 = ans_process(rank_args(run, 1, 2, port, "--resume"));
    std::string seen1;
    ASSERT_TRUE(read_until(r0, "rank 0 of 2 joined"));
    ASSERT_TRUE(read_until(r1, "rank 1 of 2 joined", &seen1));
    EXPECT_NE(seen1.find("has no checkpoint"), std::string::npos) << seen1;
    EXPECT_EQ(r0.stop(SIGINT), 0);
    EXPECT_EQ(r1.wait(), 0);
    EXPECT_TRUE(fs::exists(run / "rank-1" / "checkpoint" / "checkpoint.pt"));
  }
  // Another world size: refused before joining anyone.
  test::ChildProcess r0 = ans_process(rank_args(run, 0, 3, free_port(), "--resume"));
  const std::string out = rest(r0);
  EXPECT_EQ(r0.wait(), 1);
  EXPECT_NE(out.find("was trained with --world-size 2; resume it with the same"), std::string::npos) << out;
}

// A rank that hangs (SIGSTOP: a frozen host) stops the other after --dp-timeout-s, named.
TEST(DataParallelProcesses, AHungRankStopsTheOtherAfterTheTimeout) {
  test::TempDir tmp("ans-dp-hang");
  const fs::path run = tmp.path / "run";
  const int port = free_port();
  test::ChildProcess r0 = ans_process(rank_args(run, 0, 2, port, "--dp-timeout-s 5"));
  test::ChildProcess r1 = ans_process(rank_args(run, 1, 2, port, "--dp-timeout-s 5"));
  ASSERT_TRUE(read_until(r0, "rank 0 of 2 joined"));
  ASSERT_TRUE(read_until(r1, "rank 1 of 2 joined"));
  ::kill(r1.pid(), SIGSTOP);
  const std::string out = rest(r0);
  EXPECT_EQ(r0.wait(), 1) << out;
  EXPECT_NE(out.find("trainer rank 0: "), std::string::npos) << out;
  EXPECT_TRUE(fs::exists(run / "checkpoint" / "checkpoint.pt"));
  ::kill(r1.pid(), SIGKILL);
}

}  // namespace
}  // namespace ans
