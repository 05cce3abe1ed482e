#include "trainer/service/trainer_run.h"

#include <chrono>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>

#include "common/error.h"
#include "common/log.h"
#include "dds/participant.h"
#include "trainer/metrics.h"
#include "trainer/report.h"
#include "trainer/service/weights_publisher.h"

namespace ans::trainer {
namespace {

using Clock = std::chrono::steady_clock;

// The wall time of the run so far (the last record of an earlier process of the same run).
double previous_wall_s(const std::filesystem::path& log) {
  std::ifstream in(log);
  double w = 0;
  for (std::string line; std::getline(in, line);) {
    try {
      const auto j = nlohmann::json::parse(line);
      if (j.contains("wall_s") && j["wall_s"].is_number()) w = j["wall_s"].get<double>();
    } catch (const nlohmann::json::exception&) {
    }
  }
  return w;
}

}  // namespace

void TrainerRunConfig::validate() const {
  require(!run_dir.empty(), "trainer: --run is required");
  learner.validate();
  intake.validate();
  dds.validate();
  require(seconds >= 0, "trainer: --seconds must be >= 0");
  require(broadcast_every >= 1 && broadcast_every_s > 0, "trainer: --broadcast-every and --broadcast-every-s must be positive");
  require(checkpoint_every >= 1, "trainer: --checkpoint-every must be >= 1");
  require(!(resume && !init_weights.empty()),
          "trainer: --init-weights starts a new run; --resume continues one from its checkpoint (give one of them)");
  require(metrics_every_s > 0 && progress_every_s > 0, "trainer: metrics and progress periods must be positive");
}

TrainerRunResult run_trainer(const TrainerRunConfig& config, const std::function<bool()>& stop) {
  config.validate();
  const auto& dir = config.run_dir;
  const auto ckpt = dir / "checkpoint";
  require(config.resume || !Learner::checkpoint_exists(ckpt),
          "trainer: run '" + dir.string() + "' already has a checkpoint (use --resume, or another --run)");
  std::filesystem::create_directories(dir);

  Learner learner(config.learner);
  if (config.resume) {
    learner.load(ckpt);
    log::info("trainer", "resumed ", ckpt.string(), ": ", learner.counters().slam_updates, " SLAM, ",
              learner.counters().local_updates, " local, ", learner.counters().ppo_updates, " PPO updates, weights v",
              learner.counters().version, ", ", learner.memory().size(), " samples in memory");
  } else if (!config.init_weights.empty()) {
    learner.init_weights(config.init_weights);
    log::info("trainer", "networks initialised from ", config.init_weights.string(), " (optimisers fresh)");
  }
  dds::DdsConfig dc = config.dds;
  dc.transport.shm = false;  // UDP only: a SIGSTOPped worker must not stall the broadcast (docs/DDS.md)
  dc.transport.data_sharing = false;
  if (dc.security.enabled() && dc.security.identity.empty()) dc.security.identity = "trainer";
  dds::Participant participant(dc);
  WeightsPublisher publisher(participant);
  SampleIntake intake(participant, config.intake);

  const double wall0 = previous_wall_s(dir / "metrics.jsonl");
  MetricsLog jsonl(dir / "metrics.jsonl");
  CsvLog csv(dir / "metrics.csv");

  const auto t0 = Clock::now();
  auto since = [](Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); };
  auto total_updates = [&] {
    const auto& c = learner.counters();
    return c.slam_updates + c.local_updates + c.ppo_updates;
  };

  std::uint64_t updates_at_broadcast = total_updates(), updates_at_ckpt = total_updates();
  auto broadcast = [&] {
    const auto blobs = learner.next_weights();
    const std::uint64_t v = learner.counters().version;
    for (const auto& [model, bytes] : blobs) publisher.publish(model, v, bytes);
    learner.export_weights(dir);
    updates_at_broadcast = total_updates();
    log::debug("trainer", "weights v", v, " broadcast to ", publisher.matched(), " workers");
  };
  auto checkpoint = [&] {
    learner.save(ckpt, config.checkpoint_memory);
    updates_at_ckpt = total_updates();
  };
  broadcast();  // every worker starts from the trainer's current weights
  auto last_broadcast = Clock::now(), last_metrics = Clock::now(), last_progress = Clock::now();

  LearnerCounters prev = learner.counters();
  double prev_net = learner.network_seconds();
  std::uint64_t prev_bytes = 0;
  auto record = [&] {
    const double dt = std::max(1e-9, since(last_metrics));
    last_metrics = Clock::now();
    const LearnerCounters& c = learner.counters();
    const IntakeStats is = intake.stats();
    std::vector<std::pair<std::string, double>> v = learner.take_metrics();
    const double net = learner.network_seconds();
    const std::size_t mem = learner.memory().size();
    v.insert(v.begin(), {
        {"wall_s", wall0 + since(t0)},
        {"frames_received_per_s", static_cast<double>(c.steps - prev.steps) / dt},
        {"frames_trained_per_s", static_cast<double>(c.frames_trained - prev.frames_trained) / dt},
        {"bytes_received", static_cast<double>(is.bytes)},  // sample payload since the start (this process)
        {"bytes_received_per_s", static_cast<double>(is.bytes - prev_bytes) / dt},
        {"bytes_per_env_step", c.steps > prev.steps ? static_cast<double>(is.bytes - prev_bytes) /
                                                          static_cast<double>(c.steps - prev.steps) : 0.0},
        {"updates_per_s", static_cast<double>((c.slam_updates + c.local_updates + c.ppo_updates) -
                                              (prev.slam_updates + prev.local_updates + prev.ppo_updates)) / dt},
        {"network_share", (net - prev_net) / dt},
        {"slam_ratio", c.steps > 0 ? static_cast<double>(c.slam_updates) / c.steps : 0.0},
        {"slam_ratio_target", config.learner.slam_updates / config.learner.slam_per_steps},
        {"slam_updates", static_cast<double>(c.slam_updates)},
        {"local_updates", static_cast<double>(c.local_updates)},
        {"ppo_updates", static_cast<double>(c.ppo_updates)},
        {"env_steps", static_cast<double>(c.steps)},
        {"memory_samples", static_cast<double>(mem)},
        {"memory_bytes_per_sample", mem > 0 ? static_cast<double>(learner.memory().bytes_used()) / mem : 0.0},
        {"credit_dropped", c.credit_dropped},
        {"columns_stale", static_cast<double>(c.columns_stale)},
        {"pair_breaks", static_cast<double>(c.pair_breaks)},
        {"rejected", static_cast<double>(c.rejected + is.rejected)},
        {"queue_dropped", static_cast<double>(is.queue_dropped)},
        {"worker_lost_messages", static_cast<double>(is.lost_messages)},
        {"weights_version", static_cast<double>(c.version)},
    });
    jsonl.write(static_cast<int64_t>(total_updates()), v);
    csv.write(static_cast<int64_t>(total_updates()), v);
    prev = c;
    prev_net = net;
    prev_bytes = is.bytes;
  };

  std::vector<FromWorker<learned::StepSample>> steps;
  std::vector<FromWorker<learned::GlobalSample>> globals;
  std::vector<FromWorker<learned::EpisodeSummary>> episodes;
  Clock::time_point last_reject_log{};
  std::uint64_t rejected_logged = 0;
  auto rejected = [&](const std::string& worker, const std::string& why) {
    if (since(last_reject_log) < 1.0) return;  // one line a second at most
    last_reject_log = Clock::now();
    log::warn("trainer", "rejected a sample from ", worker, ": ", why, " (", learner.counters().rejected - rejected_logged,
              " since the last line)");
    rejected_logged = learner.counters().rejected;
  };
  while (!stop() && (config.seconds <= 0 || since(t0) < config.seconds)) {
    steps.clear(), globals.clear(), episodes.clear();
    intake.drain(steps, globals, episodes);
    for (auto& s : steps)
      if (auto why = learner.add_step(s.worker, std::move(s.sample))) rejected(s.worker, *why);
    for (auto& g : globals)
      if (auto why = learner.add_global(g.worker, std::move(g.sample))) rejected(g.worker, *why);
    for (auto& e : episodes) learner.add_episode(e.worker, e.sample);

    const std::string kind = learner.train_once();
    if (kind.empty()) intake.wait(std::chrono::milliseconds(20));
    const std::uint64_t n = total_updates();
    if (n - updates_at_broadcast >= static_cast<std::uint64_t>(config.broadcast_every) ||
        (n > updates_at_broadcast && since(last_broadcast) >= config.broadcast_every_s)) {
      broadcast();
      last_broadcast = Clock::now();
    }
    if (n - updates_at_ckpt >= static_cast<std::uint64_t>(config.checkpoint_every)) checkpoint();
    if (since(last_metrics) >= config.metrics_every_s) record();
    if (since(last_progress) >= config.progress_every_s) {
      last_progress = Clock::now();
      const LearnerCounters& c = learner.counters();
      const IntakeStats is = intake.stats();
      log::info("trainer", intake.matched_workers(), " workers, ", c.steps, " steps (", is.queue_dropped,
                " dropped, ", is.lost_messages, " lost at workers), memory ", learner.memory().size(), ", updates: ",
                c.slam_updates, " SLAM (", c.steps > 0 ? static_cast<double>(c.slam_updates) / c.steps : 0.0,
                "/step, target ", config.learner.slam_updates / config.learner.slam_per_steps, "), ",
                c.local_updates, " local, ", c.ppo_updates, " PPO, weights v", c.version, ", net ",
                static_cast<int>(100 * learner.network_seconds() / std::max(1e-9, since(t0))), "% of wall");
    }
  }
  record();
  checkpoint();
  write_html_report(dir);
  TrainerRunResult r;
  r.counters = learner.counters();
  r.intake = intake.stats();
  r.wall_s = since(t0);
  r.network_s = learner.network_seconds();
  log::info("trainer", "stopped after ", static_cast<int>(r.wall_s), " s: checkpoint ", ckpt.string(), ", report ",
            (dir / "report.html").string());
  return r;
}

}  // namespace ans::trainer
