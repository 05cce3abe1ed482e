// The learned agent's round: Neural SLAM (update), then global / local policies (act_batch), each one batched
// network call; per-env work (aggregation, planning, samples) runs on the stack's pool.
#include "agent/learned/ans_agent.h"
#include "agent/learned/ans_agent_impl.h"

namespace ans::learned {

using namespace detail;

void AnsConfig::validate() const {
  networks::Arch::by_name(arch);
  require(goal_interval_steps >= 1, "ans: goal_interval_steps must be >= 1");
  require(reward_per_m2 >= 0.0, "ans: reward_per_m2 must be >= 0");
  require(mode == Mode::Eval || eval_goals != GoalChoice::Frontier,
          "ans: frontier goals (the ablation without the global policy) are for eval only: PPO needs the policy's goals");
  require(mode == Mode::Eval || eval_goals != GoalChoice::Point, "ans: PointGoal (point goals) is for eval only");
  require(point_stop_radius_m > 0.0, "ans: point_stop_radius_m must be positive");
  planner.validate();
}

Mode parse_mode(std::string_view s) {
  if (s == "train") return Mode::Train;
  if (s == "eval") return Mode::Eval;
  throw Error("ans: mode '" + std::string(s) + "' is not train or eval");
}

GoalChoice parse_goal_choice(std::string_view s) {
  if (s == "sample") return GoalChoice::Sample;
  if (s == "mean") return GoalChoice::Mean;
  if (s == "frontier") return GoalChoice::Frontier;
  if (s == "point") return GoalChoice::Point;
  throw Error("ans: global goals '" + std::string(s) + "' is not sample, mean, frontier or point");
}

ExpertFrame parse_expert_frame(std::string_view s) {
  if (s == "true") return ExpertFrame::True;
  if (s == "estimate") return ExpertFrame::Estimate;
  throw Error("ans: expert frame '" + std::string(s) + "' is not true or estimate");
}

LocalMode parse_local_mode(std::string_view s) {
  if (s == "network") return LocalMode::Network;
  if (s == "deterministic") return LocalMode::Deterministic;
  throw Error("ans: local policy '" + std::string(s) + "' is not network or deterministic");
}

void AnsAgent::Impl::flush() {
  ++timing.rounds;
  timing.env_steps += round_k;
  timing.network_ms += round_net_ms;
  timing.agent_ms += round_k > 0 ? ms_since(round_start) : 0.0;
  for (std::size_t env = 0; env < n; ++env) {
    if (round_row[env] < 0) continue;
    Env& e = envs[env];
    e.net_ms += round_net_ms;
    if (!e.finished) continue;
    e.finished = false;
    e.summary.network_ms = e.net_ms;
    e.summary.step_ms = e.step_ms;
    if (sink != nullptr) sink->on_episode(e.summary);
  }
  if (sink != nullptr && round_k > 0)
    sink->on_round(std::span<const StepSample>(steps_out.data(), config.step_samples ? round_k : 0),
                   std::span<const GlobalSample>(globals_out.data(), globals_count));
  globals_count = 0;
  std::fill(round_row.begin(), round_row.end(), -1);
  round_k = 0;
}

AnsAgent::AnsAgent(std::size_t num_envs, const AnsConfig& config, const mapping::MapperConfig& map)
    : Policy(num_envs), impl_(std::make_unique<Impl>(num_envs, config, map)) {}

AnsAgent::~AnsAgent() = default;

void AnsAgent::reset(std::size_t env, const nav::GridSpec& map, std::uint64_t seed) {
  Impl::Env& e = impl_->envs.at(env);
  const nav::GridSpec s = impl_->aggregator.map_spec();
  require(map.width == s.width && map.height == s.height && std::abs(map.cell_m - s.cell_m) < 1e-12,
          "ans: the stack's map differs from the agent's map config");
  impl_->planner.reset(e.planner, map);
  if (impl_->frontier) impl_->frontier->reset(env, map, seed);
  if (e.visited.data.size() != static_cast<std::size_t>(map.size())) e.visited = nav::Grid<std::uint8_t>(map, 0);
  e.visited.spec = map;
  std::fill(e.visited.data.begin(), e.visited.data.end(), std::uint8_t{0});
  e.rng = make_rng(seed, 0x414e53);
  e.has_goal = e.has_pending = e.finished = false;
  e.steps_since_goal = e.decision = e.step = 0;
}

void AnsAgent::reset(std::size_t env, const policies::EpisodeStart& episode) {
  Impl::Env& e = impl_->envs.at(env);
  e.episode = impl_->next_episode++;
  e.T_world_map = episode.T_world_map;
  e.T_map_odom = Pose2{};
  e.net_ms = e.step_ms = 0.0;
  e.timed = false;
  e.last_action = motion::Action::TurnLeft;
  if (e.expert) e.expert->reset();
  torch::NoGradGuard no_grad;
  impl_->ego_prev[static_cast<std::int64_t>(env)].zero_();
  impl_->hidden[static_cast<std::int64_t>(env)].zero_();
}

void AnsAgent::observe(std::size_t env, const Pose2& before, const Pose2& after, motion::Action action) {
  impl_->planner.observe_motion(impl_->envs.at(env).planner, before, after, action == motion::Action::Forward);
  if (impl_->frontier) impl_->frontier->observe(env, before, after, action);
}

motion::Action AnsAgent::act(std::size_t env, const policies::PolicyInput& in) {
  motion::Action a = motion::Action::TurnLeft;
  act_batch(std::span<const std::size_t>(&env, 1), std::span<const policies::PolicyInput>(&in, 1),
            std::span<motion::Action>(&a, 1), [](std::size_t count, const std::function<void(std::size_t)>& body) {
              for (std::size_t k = 0; k < count; ++k) body(k);
            });
  return a;
}

void AnsAgent::act_batch(std::span<const std::size_t> envs, std::span<const policies::PolicyInput> in,
                         std::span<motion::Action> out, const policies::ParallelFor& parallel) {
  impl_->act(envs, in, out, parallel);
}

std::optional<Eigen::Vector2d> AnsAgent::long_term_goal(std::size_t env) const {
  const Impl::Env& e = impl_->envs.at(env);
  return e.has_goal ? std::optional<Eigen::Vector2d>(e.goal) : std::nullopt;
}

void AnsAgent::update(std::span<const std::size_t> envs, std::span<const policies::AgentObservation> obs,
                      std::span<Pose2> T_map_agent, std::span<mapping::MapState> maps,
                      const policies::ParallelFor& parallel) {
  impl_->perceive(envs, obs, T_map_agent, maps, parallel);
}

void AnsAgent::set_sink(SampleSink* sink) { impl_->sink = sink; }
bool AnsAgent::apply_weights(const std::string& model, std::uint64_t version, const std::string& bytes) {
  return impl_->weights.apply(model, version, bytes);
}
void AnsAgent::load_weights_dir(const std::string& dir) {
  const networks::MapperInput trained = networks::read_slam_info(dir);
  if (trained != impl_->config.mapper_input)
    throw Error("weights " + dir + ": trained with --mapper-input " + networks::mapper_input_name(trained) +
                ", this agent runs --mapper-input " + networks::mapper_input_name(impl_->config.mapper_input));
  impl_->weights.load_dir(dir);
  const std::filesystem::path verdict = std::filesystem::path(dir) / "slam_pose.json";
  if (!impl_->config.pose_estimator || !impl_->config.pose_if_better || !std::filesystem::exists(verdict)) return;
  const nlohmann::json j = read_json_file(verdict);
  const auto number = [&](const char* key) {
    if (!j.contains(key) || !j[key].is_number())
      throw Error("weights: " + verdict.string() + " has no number '" + key + "'");
    return j[key].get<double>();
  };
  const double pose = number("heldout_pose_mse"), odometry = number("heldout_odometry_mse");
  // Episode ends, when the trainer saw any: a biased estimator can beat odometry per step and still drift further.
  const bool episodes = j.contains("episode_pose_error_m");
  const double ep_pose = episodes ? number("episode_pose_error_m") : 0.0;
  const double ep_odometry = episodes ? number("episode_odometry_error_m") : 0.0;
  impl_->use_pose = pose < odometry && (!episodes || ep_pose < ep_odometry);
  // A warning when it is off: the run then differs from the reference's always-on correction.
  log::emit(impl_->use_pose ? log::Level::Info : log::Level::Warn, "ans", "pose estimator: held-out MSE ", pose,
            " vs raw odometry ", odometry,
            episodes ? ", episode-end error " + std::to_string(ep_pose) + " vs " + std::to_string(ep_odometry) + " m"
                     : std::string(),
            " (", verdict.string(),
            impl_->use_pose ? "): applying its correction" : "): not better, using raw odometry");
}

bool AnsAgent::pose_correction_used() const { return impl_->use_pose; }
void AnsAgent::save_weights_dir(const std::string& dir) const {
  impl_->weights.save_dir(dir);
  networks::write_slam_info(dir, impl_->config.mapper_input);
}
std::string AnsAgent::weights_bytes(const std::string& model) const { return impl_->weights.bytes(model); }
std::uint64_t AnsAgent::weights_version(const std::string& model) const { return impl_->weights.version(model); }
const AnsConfig& AnsAgent::config() const { return impl_->config; }
int AnsAgent::frame_size() const { return impl_->S; }
int AnsAgent::vision_range() const { return impl_->V; }
int AnsAgent::global_size() const { return impl_->G; }
std::span<const float> AnsAgent::prediction(std::size_t env) const { return impl_->pred(env); }
const AnsTiming& AnsAgent::timing() const { return impl_->timing; }

}  // namespace ans::learned
