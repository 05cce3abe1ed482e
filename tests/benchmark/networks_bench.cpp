// Training-step time of the learned modules for --arch paper and small at batch 8 and 72 (items/s = samples/s).
// ans_networks_bench [--benchmark_filter=...]; threads from ANS_TORCH_THREADS (default: all cores).
#include <benchmark/benchmark.h>
#include <torch/torch.h>

#include <cstdlib>

#include "agent/networks/modules.h"
#include "trainer/imitation.h"
#include "trainer/ppo.h"
#include "trainer/runtime.h"
#include "trainer/slam_update.h"

namespace {
using namespace ans;

networks::Arch arch_of(int64_t k) { return k == 0 ? networks::Arch::paper() : networks::Arch::small(); }

trainer::SlamBatch random_batch(const networks::Arch& a, int n) {
  trainer::SlamBatch b;
  b.size = n;
  const size_t frame = static_cast<size_t>(a.frame_size) * a.frame_size * 3, cells = 2 * static_cast<size_t>(a.vision_range) * a.vision_range;
  std::mt19937 rng(1);
  b.rgb_prev.resize(n * frame);
  b.rgb_curr.resize(n * frame);
  for (auto& v : b.rgb_prev) v = static_cast<uint8_t>(rng());
  for (auto& v : b.rgb_curr) v = static_cast<uint8_t>(rng());
  b.gt_ego.resize(n * cells);
  for (auto& v : b.gt_ego) v = static_cast<float>(rng() & 1);
  b.odometry.assign(n * 3, 0.1f);
  b.true_change.assign(n * 3, 0.12f);
  return b;
}

void label(benchmark::State& st, const networks::Arch& a, int n) {
  st.SetItemsProcessed(st.iterations() * n);
  st.SetLabel(a.name + " batch " + std::to_string(n));
}

// One SLAM update (mapper on both frames, pose estimator, BCE + BCE + MSE, Adam), from a decoded batch.
void BM_SlamUpdate(benchmark::State& st) {
  const auto a = arch_of(st.range(0));
  const int n = static_cast<int>(st.range(1));
  trainer::SlamTrainer t(networks::NeuralSlam(a), {});
  const auto b = random_batch(a, n);
  t.update(b);  // warm-up: first-touch allocations
  for (auto _ : st) benchmark::DoNotOptimize(t.update(b).total);
  label(st, a, n);
}

// One PPO minibatch step of the global policy (forward, loss, backward, clip, Adam).
void BM_PpoStep(benchmark::State& st) {
  const auto a = arch_of(st.range(0));
  const int n = static_cast<int>(st.range(1)), G = a.global.G;
  networks::GlobalPolicyNet net(a);
  trainer::PpoConfig c;
  c.epochs = 1;
  c.mini_batches = 1;
  trainer::PpoTrainer t(net, c);
  trainer::RolloutStorage r(1, n, G, torch::kCPU);
  r.maps.uniform_();
  r.compute_returns(torch::ones({n}), c);
  t.update(r);
  for (auto _ : st) benchmark::DoNotOptimize(t.update(r).value_loss);
  label(st, a, n);
}

// One imitation update of the local policy over 5 steps (T x batch frames).
void BM_ImitationUpdate(benchmark::State& st) {
  const auto a = arch_of(st.range(0));
  const int n = static_cast<int>(st.range(1)), T = 5, S = a.frame_size;
  trainer::ImitationTrainer t(networks::LocalPolicyNet(a), {});
  trainer::ImitationSequence s{torch::rand({T, n, 3, S, S}), torch::zeros({T, n, 3}, torch::kLong), torch::ones({T, n}),
                               torch::zeros({T, n}, torch::kLong)};
  const auto h = torch::zeros({n, a.local.hidden});
  t.update(s, h);
  for (auto _ : st) benchmark::DoNotOptimize(t.update(s, h).loss);
  st.SetItemsProcessed(st.iterations() * n * T);
  st.SetLabel(a.name + " batch " + std::to_string(n) + " x 5 steps");
}

// Worker-side Neural SLAM per environment step: one mapper pass + pose estimator, no gradient.
void BM_SlamInference(benchmark::State& st) {
  const auto a = arch_of(st.range(0));
  const int n = static_cast<int>(st.range(1)), S = a.frame_size, V = a.vision_range;
  networks::NeuralSlam net(a);
  net->eval();
  torch::NoGradGuard g;
  const auto rgb = torch::rand({n, 3, S, S}), prev = torch::rand({n, 2, V, V}), odo = torch::zeros({n, 3});
  for (auto _ : st) benchmark::DoNotOptimize(net->forward_with_prev(prev, rgb, odo).ego.data_ptr());
  label(st, a, n);
}

void args(benchmark::internal::Benchmark* b) {
  for (int arch : {0, 1})
    for (int n : {8, 72}) b->Args({arch, n});
  b->Unit(benchmark::kMillisecond)->MinTime(2.0)->UseRealTime();
}

BENCHMARK(BM_SlamUpdate)->Apply(args);
BENCHMARK(BM_PpoStep)->Apply(args);
BENCHMARK(BM_ImitationUpdate)->Apply(args);
BENCHMARK(BM_SlamInference)->Apply(args);

}  // namespace

int main(int argc, char** argv) {
  const char* env = std::getenv("ANS_TORCH_THREADS");
  ans::trainer::init_runtime({env ? std::atoi(env) : 0, true});
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
