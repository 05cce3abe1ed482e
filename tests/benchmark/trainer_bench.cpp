// What training costs under the reference schedule (docs/LEARNING.md "Schedule"), per arch (paper, small), on the
// trainer's own update sizes: one SLAM update of batch 72 (plus gathering that batch from a JPEG SlamMemory), one
// PPO update of a 40 x N rollout (4 epochs, N / 2 mini-batches), one imitation update of 8 sequences x 5 steps, and
// the worker's no-grad acting passes for 4 envs (mapper + pose estimator, global policy, local policy). After the
// runs it prints the derived frames/s: one env step ("frame") of the reference schedule costs
//   10/72 SLAM updates + 1/(40 N 25) PPO update + 1/(8 x 5) imitation update        (trainer)
//   + 1/4 mapper+pose pass + 1/4 local pass + 1/(4 x 25) global pass               (acting, in the workers)
// ans_trainer_bench [--benchmark_filter=...]; LibTorch threads from ANS_TORCH_THREADS (default 2, the dev box),
// precision from ANS_PRECISION (fp32 | bf16 | auto, the default).
#include <benchmark/benchmark.h>
#include <torch/torch.h>

#include <cstdio>
#include <cstdlib>
#include <map>
#include <random>
#include <string>

#include "agent/networks/modules.h"
#include "trainer/imitation.h"
#include "trainer/ppo.h"
#include "trainer/runtime.h"
#include "trainer/slam_memory.h"
#include "trainer/slam_update.h"

namespace {
using namespace ans;

constexpr int kSlamBatch = 72, kPpoSteps = 40, kPpoEnvs = 4, kLocalBatch = 8, kLocalSteps = 5, kActEnvs = 4;
constexpr int kGlobalEvery = 25;                         // steps per global decision
constexpr double kSlamUpdatesPerStep = 10.0 / 72.0;      // 10 updates per step of 72 envs

// Frames with some structure (smooth gradients + noise), so JPEG sizes are not those of white noise.
std::vector<uint8_t> frames(int n, int S, std::mt19937& rng) {
  std::vector<uint8_t> out(static_cast<size_t>(n) * S * S * 3);
  for (int i = 0; i < n; ++i)
    for (int y = 0; y < S; ++y)
      for (int x = 0; x < S; ++x)
        for (int c = 0; c < 3; ++c)
          out[((static_cast<size_t>(i) * S + y) * S + x) * 3 + c] =
              static_cast<uint8_t>((x * (c + 1) + y * 2 + i * 17) % 200 + rng() % 40);
  return out;
}

trainer::SlamBatch random_batch(const networks::Arch& a, int n) {
  std::mt19937 rng(1);
  trainer::SlamBatch b;
  b.size = n;
  b.rgb_prev = frames(n, a.frame_size, rng);
  b.rgb_curr = frames(n, a.frame_size, rng);
  b.gt_ego.resize(static_cast<size_t>(n) * 2 * a.vision_range * a.vision_range);
  for (auto& v : b.gt_ego) v = static_cast<float>(rng() & 1);
  b.odometry.assign(n * 3, 0.1f);
  b.true_change.assign(n * 3, 0.12f);
  return b;
}

void slam_update(benchmark::State& st, networks::Arch a) {
  trainer::SlamTrainer t(networks::NeuralSlam(a), {});
  const auto b = random_batch(a, kSlamBatch);
  t.update(b);  // warm-up: first-touch allocations
  for (auto _ : st) benchmark::DoNotOptimize(t.update(b).total);
  st.SetItemsProcessed(st.iterations() * kSlamBatch);
}

// Sampling + JPEG-decoding one batch of 72 pairs from the memory (what precedes every SLAM update).
void slam_gather(benchmark::State& st, networks::Arch a) {
  trainer::SlamMemoryConfig mc;
  mc.capacity = 512;
  mc.max_bytes = 256ull << 20;
  mc.frame_size = a.frame_size;
  mc.vision_range = a.vision_range;
  trainer::SlamMemory memory(mc);
  const auto b = random_batch(a, 256);
  const size_t frame = static_cast<size_t>(a.frame_size) * a.frame_size * 3;
  const size_t cells = 2 * static_cast<size_t>(a.vision_range) * a.vision_range;
  for (int i = 0; i < b.size; ++i)
    memory.push({{b.rgb_prev.data() + i * frame, frame}, {b.rgb_curr.data() + i * frame, frame},
                 {b.gt_ego.data() + i * cells, cells}, {}, Pose2{0.1, 0, 0}, Pose2{0.12, 0, 0}});
  Rng rng(3);
  trainer::SlamBatch out;
  for (auto _ : st) {
    memory.sample(kSlamBatch, rng, out);
    benchmark::DoNotOptimize(out.rgb_curr.data());
  }
  st.SetItemsProcessed(st.iterations() * kSlamBatch);
}

// One whole PPO update (4 epochs x N/2 mini-batches) of a rollout of 40 decisions x N envs.
void ppo_update(benchmark::State& st, networks::Arch a) {
  networks::GlobalPolicyNet net(a);
  trainer::PpoConfig c;
  trainer::PpoTrainer t(net, c);
  trainer::RolloutStorage r(kPpoSteps, kPpoEnvs, a.global.G, torch::kCPU);
  r.maps.uniform_();
  r.rewards.uniform_(0, 0.1);
  r.compute_returns(torch::zeros({kPpoEnvs}), c);
  t.update(r);
  for (auto _ : st) benchmark::DoNotOptimize(t.update(r).value_loss);
  st.SetItemsProcessed(st.iterations() * kPpoSteps * kPpoEnvs);
}

// One imitation update: 8 sequences x 5 steps through the local policy's GRU.
void imitation_update(benchmark::State& st, networks::Arch a) {
  const int T = kLocalSteps, n = kLocalBatch, S = a.frame_size;
  trainer::ImitationTrainer t(networks::LocalPolicyNet(a), {});
  trainer::ImitationSequence s{torch::rand({T, n, 3, S, S}), torch::zeros({T, n, 3}, torch::kLong),
                               torch::ones({T, n}), torch::zeros({T, n}, torch::kLong)};
  const auto h = torch::zeros({n, a.local.hidden});
  t.update(s, h);
  for (auto _ : st) benchmark::DoNotOptimize(t.update(s, h).loss);
  st.SetItemsProcessed(st.iterations() * n * T);
}

// Worker acting passes for one round of 4 envs, eval mode, no gradient.
void act_slam(benchmark::State& st, networks::Arch a) {
  const int n = kActEnvs, S = a.frame_size, V = a.vision_range;
  networks::NeuralSlam net(a);
  net->eval();
  torch::NoGradGuard g;
  const auto rgb = torch::rand({n, 3, S, S}), prev = torch::rand({n, 2, V, V}), odo = torch::zeros({n, 3});
  for (auto _ : st) benchmark::DoNotOptimize(net->forward_with_prev(prev, rgb, odo).ego.data_ptr());
  st.SetItemsProcessed(st.iterations() * n);
}

void act_global(benchmark::State& st, networks::Arch a) {
  const int n = kActEnvs, G = a.global.G;
  networks::GlobalPolicyNet net(a);
  net->eval();
  torch::NoGradGuard g;
  const auto maps = torch::rand({n, 8, G, G}), bins = torch::zeros({n}, torch::kLong);
  for (auto _ : st) benchmark::DoNotOptimize(net->forward(maps, bins).mean.data_ptr());
  st.SetItemsProcessed(st.iterations() * n);
}

void act_local(benchmark::State& st, networks::Arch a) {
  const int n = kActEnvs, S = a.frame_size;
  networks::LocalPolicyNet net(a);
  net->eval();
  torch::NoGradGuard g;
  const auto rgb = torch::rand({n, 3, S, S}), bins = torch::zeros({n, 3}, torch::kLong);
  const auto h = torch::zeros({n, a.local.hidden}), masks = torch::ones({n});
  for (auto _ : st) benchmark::DoNotOptimize(net->forward(rgb, bins, h, masks).logits.data_ptr());
  st.SetItemsProcessed(st.iterations() * n);
}

// Console output as usual, plus each run's wall time (ms) by name for the derived schedule figures.
class Recorder : public benchmark::ConsoleReporter {
 public:
  std::map<std::string, double> ms;
  void ReportRuns(const std::vector<Run>& runs) override {
    for (const auto& r : runs) ms[r.run_name.function_name] = r.GetAdjustedRealTime();
    ConsoleReporter::ReportRuns(runs);
  }
};

void print_schedule(const std::map<std::string, double>& ms, const std::string& arch) {
  auto get = [&](const std::string& what) {
    const auto it = ms.find(what + "/" + arch);
    return it == ms.end() ? -1.0 : it->second / 1000.0;
  };
  const double slam = get("slam_update"), gather = get("slam_gather"), ppo = get("ppo_update"),
               imit = get("imitation_update"), a_slam = get("act_slam"), a_glob = get("act_global"),
               a_loc = get("act_local");
  if (slam < 0 || gather < 0 || ppo < 0 || imit < 0 || a_slam < 0 || a_glob < 0 || a_loc < 0) return;
  const double s_slam = kSlamUpdatesPerStep * (slam + gather);
  const double s_ppo = ppo / (kPpoSteps * kPpoEnvs * kGlobalEvery);
  const double s_imit = imit / (kLocalBatch * kLocalSteps);
  const double s_act = a_slam / kActEnvs + a_loc / kActEnvs + a_glob / (kActEnvs * kGlobalEvery);
  const double trainer = s_slam + s_ppo + s_imit;
  std::printf(
      "schedule %s: per frame SLAM %.1f ms + PPO %.2f ms + imitation %.1f ms = trainer %.1f ms; acting %.1f ms\n"
      "schedule %s: %.2f frames/s trainer only, %.2f frames/s trainer + acting on the same cores; "
      "SLAM share of the trainer %.0f%%\n",
      arch.c_str(), 1e3 * s_slam, 1e3 * s_ppo, 1e3 * s_imit, 1e3 * trainer, 1e3 * s_act, arch.c_str(), 1.0 / trainer,
      1.0 / (trainer + s_act), 100.0 * s_slam / trainer);
}

}  // namespace

int main(int argc, char** argv) {
  const char* env = std::getenv("ANS_TORCH_THREADS");
  ans::trainer::RuntimeConfig rc;
  rc.threads = env ? std::atoi(env) : 2;
  if (const char* p = std::getenv("ANS_PRECISION")) rc.precision = p;
  ans::trainer::init_runtime(rc);
  for (const auto& name : {"paper", "small"}) {
    const auto a = ans::networks::Arch::by_name(name);
    const std::string s = name;
    for (auto& [what, fn] : std::initializer_list<std::pair<const char*, void (*)(benchmark::State&, ans::networks::Arch)>>{
             {"slam_update", slam_update}, {"slam_gather", slam_gather}, {"ppo_update", ppo_update},
             {"imitation_update", imitation_update}, {"act_slam", act_slam}, {"act_global", act_global},
             {"act_local", act_local}})
      benchmark::RegisterBenchmark((std::string(what) + "/" + s).c_str(), fn, a)
          ->Unit(benchmark::kMillisecond)
          ->MinTime(1.0)
          ->UseRealTime();
  }
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  Recorder rec;
  benchmark::RunSpecifiedBenchmarks(&rec);
  for (const auto& name : {"paper", "small"}) print_schedule(rec.ms, name);
  benchmark::Shutdown();
  return 0;
}
