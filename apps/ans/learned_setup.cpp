// `--policy ans` construction and the trainer link adapter. The one TU of the program that needs the learned
// agent's library (ans_learned, LibTorch); without it every entry point throws a one-line ans::Error.
#include <mutex>
#include <span>

#include "apps/ans/agent_setup.h"
#include "apps/ans/models.h"
#include "common/log.h"

#if ANS_WITH_LEARNED
#include "agent/networks/runtime.h"
#include "agent/worker/trainer_link.h"
#endif

namespace ans::cli {

#if ANS_WITH_LEARNED
namespace {

// The agent's sample sink on the wire: every round's samples go out at once (the link never blocks).
class TrainerSink final : public learned::SampleSink {
 public:
  explicit TrainerSink(const dds::DdsConfig& config) : link(config) {}
  void on_round(std::span<const learned::StepSample> steps, std::span<const learned::GlobalSample> globals) override {
    link.publish_steps(steps);
    if (!globals.empty()) link.publish_globals(globals);
  }
  void on_episode(const learned::EpisodeSummary& summary) override { link.publish_episode(summary); }
  worker::TrainerLink link;
};

}  // namespace

LearnedAgent make_learned_agent(const LearnedOptions& o, bool train, std::size_t envs,
                                const mapping::MapperConfig& map) {
  static std::once_flag runtime_once;
  std::call_once(runtime_once, [&] {
    networks::RuntimeConfig rc;
    rc.threads = o.torch_threads;
    rc.precision = o.precision;
    networks::init_runtime(rc);
  });
  learned::AnsConfig c;
  c.arch = o.arch;
  c.mode = train ? learned::Mode::Train : learned::Mode::Eval;
  c.local = learned::parse_local_mode(o.local);
  c.step_samples = o.step_samples;
  if (!o.step_samples) c.local = learned::LocalMode::Deterministic;  // nothing trains the local network
  c.pose_estimator = !o.no_pose_estimator;
  c.pose_if_better = !o.pose_estimator_always;
  c.eval_goals = learned::parse_goal_choice(o.global_goals);
  c.expert_frame = learned::parse_expert_frame(o.expert_frame);
  c.new_goal_when_reached = o.new_goal_when_reached;
  if (o.stop_radius_m > 0.0) c.point_stop_radius_m = o.stop_radius_m;
  const std::string weights = o.weights.empty() ? std::string() : resolve_weights(o.weights);
  c.mapper_input = o.mapper_input != "auto"  ? networks::parse_mapper_input(o.mapper_input)
                   : weights.empty()         ? networks::MapperInput::Rgb
                                             : networks::read_slam_info(weights);
  c.seed = o.seed;
  auto agent = std::make_unique<learned::AnsAgent>(envs, c, map);
  if (!weights.empty()) agent->load_weights_dir(weights);
  LearnedAgent out;
  out.ans = agent.get();
  out.perception = agent.get();
  out.policy = std::move(agent);
  return out;
}

void connect_trainer(LearnedAgent& agent, const dds::DdsConfig& config) {
  require(agent.ans != nullptr, "trainer link: no learned agent");
  auto sink = std::make_shared<TrainerSink>(config);
  learned::AnsAgent* ans = agent.ans;
  sink->link.on_weights([ans](const std::string& model, std::uint64_t version, std::string bytes) {
    if (ans->apply_weights(model, version, bytes)) log::info("agent", "weights ", model, " v", version, " received");
  });
  ans->set_sink(sink.get());
  agent.trainer = sink;
  log::info("agent", "trainer link ", sink->link.id(), " up (samples out, weights in)");
}

learned::AnsTiming learned_timing(const LearnedAgent& agent) {
  return agent.ans ? agent.ans->timing() : learned::AnsTiming{};
}

std::string trainer_stats(const LearnedAgent& agent) {
  if (!agent.trainer) return "";
  const worker::TrainerLinkStats s = static_cast<TrainerSink*>(agent.trainer.get())->link.stats();
  return "trainer link: " + std::to_string(s.steps_sent) + " step samples sent (" + std::to_string(s.steps_dropped) +
         " dropped), " + std::to_string(s.globals_sent) + " global, " + std::to_string(s.episodes_sent) +
         " episodes; " + std::to_string(s.weights_received) + " weight blobs received";
}

#else

namespace {
[[noreturn]] void no_torch() {
  throw Error("--policy ans needs LibTorch, and this ans was built without it (docs/LEARNING.md: Build)");
}
}  // namespace

LearnedAgent make_learned_agent(const LearnedOptions&, bool, std::size_t, const mapping::MapperConfig&) {
  no_torch();
}
void connect_trainer(LearnedAgent&, const dds::DdsConfig&) { no_torch(); }
learned::AnsTiming learned_timing(const LearnedAgent&) { return {}; }
std::string trainer_stats(const LearnedAgent&) { return ""; }

#endif

}  // namespace ans::cli
