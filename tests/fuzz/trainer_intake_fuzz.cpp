// The trainer's intake of rollout messages: arbitrary CDR bytes through the generated deserialisers (StepSamples,
// GlobalSampleMsg, EpisodeSummaryMsg; the first byte picks one and the sender), then what the intake and the
// learner do with them: wire::from_msg, then Learner::add_step / add_global / add_episode (tiny arch) and, every
// few inputs, a due update. Rejections are reasons, never exceptions. Builds without LibTorch (scripts/fuzz.sh:
// LibTorch 1.13's headers do not compile with clang 14 in C++20) stop at wire::from_msg.
#include "agent/worker/trainer_wire.h"
#include "idl/rolloutPubSubTypes.h"
#include "tests/fuzz/cdr.h"
#include "tests/fuzz/fuzz_util.h"
#include "tests/trainer/samples.h"
#if ANS_FUZZ_LEARNER
#include "trainer/learner.h"
#endif

namespace {
#if ANS_FUZZ_LEARNER
ans::trainer::Learner& learner() {
  static ans::trainer::Learner* l = [] {
    ans::trainer::TrainerConfig c;
    c.arch = "tiny";
    c.memory.capacity = 256;
    c.memory.max_bytes = 16ull << 20;
    c.slam_batch = 4;
    c.slam_min_samples = 2;
    c.local_batch = 2;
    c.ppo_envs = 1;
    c.ppo_steps = 2;
    return new ans::trainer::Learner(c);
  }();
  return *l;
}
#define ANS_LEARNER(call) (void)learner().call
#else
#define ANS_LEARNER(call) (void)0
#endif

const char* const kSenders[] = {"worker-a", "worker-b"};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  namespace wire = ans::worker::wire;
  static std::uint64_t inputs = 0;
  const std::string who = kSenders[(data[0] >> 2) & 1];
  const std::span<const std::uint8_t> cdr(data + 1, size - 1);
  ans::fuzz::accept_errors([&] {
    switch (data[0] & 3) {
      case 0: {
        ans::msg::StepSamples m;
        if (!ans::fuzz::from_cdr<ans::msg::StepSamplesPubSubType>(cdr, m)) return;
        for (const auto& sm : m.samples()) {
          ans::learned::StepSample s;
          if (!wire::from_msg(sm, s)) ANS_LEARNER(add_step(who, std::move(s)));
        }
        break;
      }
      case 1: {
        ans::msg::GlobalSampleMsg m;
        if (!ans::fuzz::from_cdr<ans::msg::GlobalSampleMsgPubSubType>(cdr, m)) return;
        ans::learned::GlobalSample g;
        if (!wire::from_msg(m, g)) ANS_LEARNER(add_global(who, std::move(g)));
        break;
      }
      default: {
        ans::msg::EpisodeSummaryMsg m;
        if (!ans::fuzz::from_cdr<ans::msg::EpisodeSummaryMsgPubSubType>(cdr, m)) return;
        ans::learned::EpisodeSummary e;
        if (!wire::from_msg(m, e)) ANS_LEARNER(add_episode(who, e));
        break;
      }
    }
    if (++inputs % 64 == 0) ANS_LEARNER(train_once());
  });
  return 0;
}

extern "C" void ans_fuzz_seeds(void (*emit)(const std::uint8_t*, std::size_t)) {
  namespace wire = ans::worker::wire;
  auto put = [&](std::uint8_t head, const std::vector<std::uint8_t>& cdr) {
    std::vector<std::uint8_t> x{head};
    x.insert(x.end(), cdr.begin(), cdr.end());
    emit(x.data(), x.size());
  };
  ans::msg::StepSamples steps;
  steps.seq(1);
  for (int k = 0; k < 2; ++k) {
    ans::msg::StepSampleMsg m;
    wire::to_msg(ans::test::step_sample(0, 1, k), m);
    steps.samples().push_back(m);
  }
  put(0, ans::fuzz::to_cdr<ans::msg::StepSamplesPubSubType>(steps));
  ans::msg::GlobalSampleMsg g;
  wire::to_msg(ans::test::global_sample(0, 1, 0), g);
  put(1, ans::fuzz::to_cdr<ans::msg::GlobalSampleMsgPubSubType>(g));
  ans::learned::EpisodeSummary e;
  e.steps = 500, e.covered_m2 = 20, e.coverage_ratio = 0.8, e.weights_version = 1;
  ans::msg::EpisodeSummaryMsg em;
  wire::to_msg(e, em);
  put(2, ans::fuzz::to_cdr<ans::msg::EpisodeSummaryMsgPubSubType>(em));
}
