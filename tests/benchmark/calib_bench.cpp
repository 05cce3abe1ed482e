// `ans calib diagnose` speed on mechanism-level logs (tests/calib/mechanism.h): 9 covariate columns + time, the
// whole grammar screened, the ladder to one effect. Targets (issue: diagnose <= 30 s at 6,000 train steps and
// <= 3 min at 60,000 on 2 cores) are in docs/BENCHMARKS.md. Run: ans_calib_bench --benchmark_filter=Diagnose
#include <benchmark/benchmark.h>

#include "calib/base_fit.h"
#include "calib/diagnose.h"
#include "tests/calib/mechanism.h"

using namespace ans;
using namespace ans::calib;

static void BM_Diagnose(benchmark::State& state) {
  const int train_episodes = static_cast<int>(state.range(0));
  mech::Scenario null_run;
  null_run.seed = 11;
  const auto null_log = mech::generate(mech::Robot{}, null_run);
  const auto base = refit_base(motion::MotionModel::builtin("ideal"),
                               make_step_set(null_log, std::vector<bool>(null_log.episodes.size(), true)))
                        .model;
  mech::Scenario s;
  s.hidden = {mech::Mechanism::SurfaceSlip};
  s.episodes = train_episodes + train_episodes / 2;
  s.seed = 12;
  const auto log = mech::generate(mech::Robot{}, s);
  std::vector<bool> held(log.episodes.size(), false);
  for (size_t e = static_cast<size_t>(train_episodes); e < held.size(); ++e) held[e] = true;
  DiagnoseOptions opt;
  opt.max_effects = 1;
  opt.threads = 2;
  for (auto _ : state) {
    const auto d = diagnose(base, log, held, opt);
    benchmark::DoNotOptimize(d.missing_effect_found);
  }
  state.counters["train_steps"] = train_episodes * 100;
}
BENCHMARK(BM_Diagnose)->Arg(60)->Arg(600)->Iterations(1)->Unit(benchmark::kSecond)->UseRealTime();

static void BM_RefitBase(benchmark::State& state) {
  mech::Scenario s;
  s.episodes = static_cast<int>(state.range(0));
  const auto log = mech::generate(mech::Robot{}, s);
  const auto set = make_step_set(log, std::vector<bool>(log.episodes.size(), true));
  for (auto _ : state) benchmark::DoNotOptimize(refit_base(motion::MotionModel::builtin("ideal"), set).model.name);
}
BENCHMARK(BM_RefitBase)->Arg(60)->Iterations(1)->Unit(benchmark::kSecond)->UseRealTime();

BENCHMARK_MAIN();
