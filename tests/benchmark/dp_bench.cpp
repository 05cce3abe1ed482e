// Data-parallel trainers on one machine (docs/BENCHMARKS.md "Data-parallel trainers"): samples trained per second
// by 1 rank x T threads against N ranks x (T / N) threads, on the trainer's two frequent updates (small arch, fp32):
// a SLAM update of batch 72 per rank and an imitation update of 8 sequences x 5 steps per rank. N ranks run as
// N forked processes joined by trainer/distributed's Collective over loopback (c10d ProcessGroupGloo), each
// averaging its gradients every step as `ans trainer --world-size N` does. Prints one line per configuration and
// the time one gradient average takes.
// ans_dp_bench [THREADS=2] [RANKS=2] [SECONDS=20]
#include <sys/wait.h>
#include <unistd.h>

#include <torch/torch.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

#include "agent/networks/modules.h"
#include "agent/networks/runtime.h"
#include "tests/trainer/free_port.h"
#include "trainer/distributed/collective.h"
#include "trainer/gradient_sync.h"
#include "trainer/imitation.h"
#include "trainer/slam_update.h"

namespace {
using namespace ans;
using Clock = std::chrono::steady_clock;

using test::free_port;

trainer::SlamBatch batch(const networks::Arch& a, int n) {
  std::mt19937 rng(1);
  trainer::SlamBatch b;
  b.size = n;
  const size_t frame = static_cast<size_t>(a.frame_size) * a.frame_size * 3;
  b.rgb_prev.resize(n * frame), b.rgb_curr.resize(n * frame);
  for (auto& v : b.rgb_prev) v = static_cast<uint8_t>(rng());
  for (auto& v : b.rgb_curr) v = static_cast<uint8_t>(rng());
  b.gt_ego.resize(static_cast<size_t>(n) * 2 * a.vision_range * a.vision_range);
  for (auto& v : b.gt_ego) v = static_cast<float>(rng() & 1);
  b.odometry.assign(n * 3, 0.1f);
  b.true_change.assign(n * 3, 0.12f);
  return b;
}

struct Result {
  double slam_per_s = 0, local_per_s = 0, sync_ms = 0, sync_mb = 0;
};

// One rank's run: updates for `seconds` each; samples/s of this rank.
Result rank_run(int rank, int ranks, int threads, int port, double seconds) {
  networks::RuntimeConfig rc;
  rc.threads = threads;
  rc.precision = "fp32";
  networks::init_runtime(rc);
  const networks::Arch a = networks::Arch::by_name("small");
  std::unique_ptr<trainer::Collective> group;
  if (ranks > 1) {
    trainer::DistributedConfig dc;
    dc.world_size = ranks, dc.rank = rank, dc.rendezvous = "127.0.0.1:" + std::to_string(port);
    group = std::make_unique<trainer::Collective>(dc);
  }
  trainer::GradientSync* sync = group ? group->gradient_sync() : nullptr;
  Result r;
  auto timed = [&](auto&& step, int samples) {
    step();  // warm-up
    std::vector<double> go = {0.0};
    const auto t0 = Clock::now();
    long n = 0;
    for (;;) {
      // Every rank stops after the same update: rank 0's clock decides.
      go[0] = rank == 0 && std::chrono::duration<double>(Clock::now() - t0).count() >= seconds ? 1.0 : 0.0;
      if (group) group->sum(go);
      if (go[0] > 0) break;
      step();
      ++n;
    }
    return static_cast<double>(n) * samples / std::chrono::duration<double>(Clock::now() - t0).count();
  };
  {
    trainer::SlamTrainer t(networks::NeuralSlam(a), {});
    t.set_sync(sync);
    const auto b = batch(a, 72);
    r.slam_per_s = timed([&] { t.update(b); }, 72);
    if (sync) {  // the gradient average alone
      auto net = t.net();
      const auto params = net->parameters();
      for (const auto& p : params) p.mutable_grad() = torch::zeros_like(p), r.sync_mb += 4e-6 * static_cast<double>(p.numel());
      const auto t0 = Clock::now();
      for (int i = 0; i < 20; ++i) sync->average(params, 1.0);
      r.sync_ms = 1000.0 * std::chrono::duration<double>(Clock::now() - t0).count() / 20;
    }
  }
  {
    networks::LocalPolicyNet net(a);
    trainer::ImitationTrainer t(net, {});
    t.set_sync(sync);
    const int T = 5, n = 8, S = a.frame_size;
    trainer::ImitationSequence s{torch::rand({T, n, 3, S, S}), torch::zeros({T, n, 3}, torch::kLong),
                                 torch::ones({T, n}), torch::zeros({T, n}, torch::kLong)};
    const auto h0 = torch::zeros({n, net->hidden_size()});
    r.local_per_s = timed([&] { t.update(s, h0); }, T * n);
  }
  return r;
}

// Runs `ranks` forked processes of `threads` each; returns the sum of their rates (and rank 0's sync time).
Result run(int ranks, int threads, double seconds) {
  const int port = free_port();
  std::vector<std::pair<pid_t, int>> kids;
  for (int r = 0; r < ranks; ++r) {
    int fds[2];
    if (::pipe(fds) != 0) std::exit(2);
    const pid_t pid = ::fork();
    if (pid == 0) {
      ::close(fds[0]);
      const Result x = rank_run(r, ranks, threads, port, seconds);
      if (::write(fds[1], &x, sizeof x) != static_cast<ssize_t>(sizeof x)) std::_Exit(3);
      std::_Exit(0);
    }
    ::close(fds[1]);
    kids.emplace_back(pid, fds[0]);
  }
  Result sum;
  for (std::size_t i = 0; i < kids.size(); ++i) {
    Result x;
    if (::read(kids[i].second, &x, sizeof x) != static_cast<ssize_t>(sizeof x)) std::exit(4);
    ::close(kids[i].second);
    ::waitpid(kids[i].first, nullptr, 0);
    sum.slam_per_s += x.slam_per_s, sum.local_per_s += x.local_per_s;
    if (i == 0) sum.sync_ms = x.sync_ms, sum.sync_mb = x.sync_mb;
  }
  return sum;
}

}  // namespace

int main(int argc, char** argv) {
  const int threads = argc > 1 ? std::atoi(argv[1]) : 2, ranks = argc > 2 ? std::atoi(argv[2]) : 2;
  const double seconds = argc > 3 ? std::atof(argv[3]) : 20;
  if (threads < ranks || ranks < 2) {
    std::fprintf(stderr, "ans_dp_bench: THREADS must be >= RANKS >= 2\n");
    return 2;
  }
  // Alternated, so a change in the machine's load shows in both.
  Result one = run(1, threads, seconds), many = run(ranks, threads / ranks, seconds);
  const Result one2 = run(1, threads, seconds), many2 = run(ranks, threads / ranks, seconds);
  one.slam_per_s = (one.slam_per_s + one2.slam_per_s) / 2, one.local_per_s = (one.local_per_s + one2.local_per_s) / 2;
  many.slam_per_s = (many.slam_per_s + many2.slam_per_s) / 2, many.local_per_s = (many.local_per_s + many2.local_per_s) / 2;
  std::printf("1 rank x %d threads:  SLAM %.1f samples/s, imitation %.1f steps/s\n", threads, one.slam_per_s,
              one.local_per_s);
  std::printf("%d ranks x %d threads: SLAM %.1f samples/s, imitation %.1f steps/s (gradient average of the SLAM "
              "net, %.1f MB: %.2f ms)\n", ranks, threads / ranks, many.slam_per_s, many.local_per_s, many.sync_mb, many.sync_ms);
  std::printf("ratio (ranks / one): SLAM %.2f, imitation %.2f\n", many.slam_per_s / one.slam_per_s,
              many.local_per_s / one.local_per_s);
  return 0;
}
