#include "trainer/service/trainer_run.h"

#include <chrono>
#include <cmath>
#include <fstream>
#include <memory>
#include <optional>
#include <nlohmann/json.hpp>

#include "common/error.h"
#include "common/log.h"
#include "dds/participant.h"
#include "trainer/distributed/share.h"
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
  distributed.validate();
}

TrainerRunResult run_trainer(const TrainerRunConfig& config, const std::function<bool()>& stop) {
  config.validate();
  const DistributedConfig& dp = config.distributed;
  const int rank = dp.rank, world = dp.world_size;
  const bool lead = rank == 0;
  const std::filesystem::path dir = lead ? config.run_dir : config.run_dir / ("rank-" + std::to_string(rank));
  const auto ckpt = dir / "checkpoint";
  require(config.resume || !Learner::checkpoint_exists(ckpt),
          "trainer: run '" + dir.string() + "' already has a checkpoint (use --resume, or another --run)");
  std::filesystem::create_directories(dir);
  // A data-parallel run resumes with the world size it was trained with (each rank's memory is its share).
  if (lead) {
    const auto info = dir / "distributed.json";
    if (config.resume && std::filesystem::exists(info)) {
      int saved = 1;
      try {
        saved = nlohmann::json::parse(std::ifstream(info)).value("world_size", 1);
      } catch (const nlohmann::json::exception& e) {
        throw Error("trainer: " + info.string() + ": " + e.what());
      }
      require(saved == world, "trainer: run '" + dir.string() + "' was trained with --world-size " +
                                  std::to_string(saved) + "; resume it with the same");
    } else if (config.resume) {
      require(world == 1, "trainer: run '" + dir.string() + "' was trained by one trainer; resume it with --world-size 1");
    }
    std::ofstream(info) << nlohmann::json{{"world_size", world}}.dump() << "\n";
  }

  Learner learner(config.learner);
  if (config.resume && !lead && !Learner::checkpoint_exists(ckpt)) {
    // It died before its first checkpoint: it takes rank 0's networks below and starts with an empty memory.
    log::warn("trainer", "rank ", rank, " has no checkpoint in ", ckpt.string(),
              ": it starts with rank 0's networks and an empty SLAM memory");
  } else if (config.resume) {
    learner.load(ckpt);
    log::info("trainer", "resumed ", ckpt.string(), ": ", learner.counters().slam_updates, " SLAM, ",
              learner.counters().local_updates, " local, ", learner.counters().ppo_updates, " PPO updates, weights v",
              learner.counters().version, ", ", learner.memory().size(), " samples in memory");
  } else if (!config.init_weights.empty()) {
    learner.init_weights(config.init_weights);
    log::info("trainer", "networks initialised from ", config.init_weights.string(), " (optimisers fresh)");
  }
  // Every rank starts from rank 0's networks, optimisers and update counters, whatever it loaded itself.
  std::unique_ptr<Collective> group;
  if (dp.enabled()) {
    group = std::make_unique<Collective>(dp);
    std::string state = lead ? learner.shared_state() : std::string();
    group->broadcast(state, 0);
    if (!lead) learner.adopt_shared_state(state);
    learner.set_gradient_sync(group->gradient_sync());
    log::info("trainer", "rank ", rank, " of ", world, " joined at ", dp.rendezvous, ": ",
              lead ? "the others start from this rank's networks" : "networks taken from rank 0");
  }
  dds::DdsConfig dc = config.dds;
  dc.transport.shm = false;  // UDP only: a SIGSTOPped worker must not stall the broadcast (docs/DDS.md)
  dc.transport.data_sharing = false;
  if (dc.security.enabled() && dc.security.identity.empty()) dc.security.identity = "trainer";
  dds::Participant participant(dc);
  std::optional<WeightsPublisher> publisher;  // rank 0 alone broadcasts (every rank holds the same weights)
  if (lead) publisher.emplace(participant);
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
  auto last_broadcast = Clock::now();
  double steps_all_ranks = 0;  // env steps received by all ranks (the last agreement's sum)
  // Every rank counts the version (PPO staleness depends on it); rank 0 publishes and exports.
  auto broadcast = [&] {
    const auto blobs = learner.next_weights();
    const std::uint64_t v = learner.counters().version;
    updates_at_broadcast = total_updates();
    last_broadcast = Clock::now();
    if (!publisher) return;
    for (const auto& [model, bytes] : blobs) publisher->publish(model, v, bytes);
    learner.export_weights(dir);
    log::debug("trainer", "weights v", v, " broadcast to ", publisher->matched(), " workers");
  };
  auto broadcast_due = [&] {
    const std::uint64_t n = total_updates();
    return n - updates_at_broadcast >= static_cast<std::uint64_t>(config.broadcast_every) ||
           (n > updates_at_broadcast && since(last_broadcast) >= config.broadcast_every_s);
  };
  auto checkpoint = [&] {
    learner.save(ckpt, config.checkpoint_memory);
    updates_at_ckpt = total_updates();
  };
  broadcast();  // every worker starts from the trainer's current weights
  auto last_metrics = Clock::now(), last_progress = Clock::now();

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
        {"world_size", static_cast<double>(world)},
        {"env_steps_all_ranks", world > 1 ? steps_all_ranks : static_cast<double>(c.steps)},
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
  auto keep = [&](const std::string& worker, std::uint32_t env, std::uint64_t episode) {
    return world == 1 || rank_of_episode(worker, env, episode, world) == rank;
  };
  std::optional<Error> lost;  // the data-parallel group failed
  // The ranks' weights are equal by construction when their arithmetic is (same LibTorch, BLAS and thread count).
  // Where it is not (hosts with other core counts reduce in another order), they drift by rounding: found at a
  // broadcast and put back to rank 0's, networks and optimisers.
  int resyncs = 0;
  auto resync_if_weights_differ = [&] {
    std::string digest = std::to_string(learner.weights_digest());
    const std::string mine = digest;
    group->broadcast(digest, 0);
    std::vector<double> differ = {digest != mine ? 1.0 : 0.0};
    group->sum(differ);
    if (differ[0] == 0) return;
    if (resyncs++ == 0 || digest != mine)
      log::warn("trainer", "rank ", rank, ": ", static_cast<int>(differ[0]), " rank(s) hold other weights than rank 0 at v",
                learner.counters().version, "; all take rank 0's (", resyncs, " time(s) so far)");
    std::string state = lead ? learner.shared_state() : std::string();
    group->broadcast(state, 0);
    if (!lead) learner.adopt_shared_state(state);
  };
  for (;;) {
    const bool want_stop = stop() || (config.seconds > 0 && since(t0) >= config.seconds);
    if (want_stop && !group) break;
    steps.clear(), globals.clear(), episodes.clear();
    intake.drain(steps, globals, episodes);
    for (auto& s : steps)
      if (keep(s.worker, s.sample.env, s.sample.episode))
        if (auto why = learner.add_step(s.worker, std::move(s.sample))) rejected(s.worker, *why);
    for (auto& g : globals)
      if (keep(g.worker, g.sample.env, g.sample.episode))
        if (auto why = learner.add_global(g.worker, std::move(g.sample))) rejected(g.worker, *why);
    for (auto& e : episodes)
      if (keep(e.worker, e.sample.env, e.sample.episode)) learner.add_episode(e.worker, e.sample);

    std::string kind;
    if (!group) {
      kind = learner.train_once();
      if (broadcast_due()) broadcast();
    } else {
      // One agreement per turn: the ranks' summed dues pick the update all of them run; any rank's stop stops
      // all; rank 0's clock says when to broadcast.
      try {
        const LearnerDue d = learner.due();
        std::vector<double> v = {d.ppo_columns, d.local_streams, d.local_backlog, d.slam_credit, d.slam_ready,
                                 want_stop ? 1.0 : 0.0, lead && broadcast_due() ? 1.0 : 0.0,
                                 static_cast<double>(learner.counters().steps)};
        group->sum(v);
        steps_all_ranks = v[7];
        if (v[5] > 0) break;
        kind = learner.choose({v[0], v[1], v[2], v[3], v[4]}, world);
        learner.train(kind);
        if (v[6] > 0) {
          broadcast();
          resync_if_weights_differ();
        }
      } catch (const Error& e) {
        log::error("trainer", e.what());
        lost = e;
        break;
      }
    }
    if (kind.empty()) intake.wait(std::chrono::milliseconds(20));
    const std::uint64_t n = total_updates();
    if (n - updates_at_ckpt >= static_cast<std::uint64_t>(config.checkpoint_every)) checkpoint();
    if (since(last_metrics) >= config.metrics_every_s) record();
    if (since(last_progress) >= config.progress_every_s) {
      last_progress = Clock::now();
      const LearnerCounters& c = learner.counters();
      const IntakeStats is = intake.stats();
      log::info("trainer", world > 1 ? "rank " + std::to_string(rank) + "/" + std::to_string(world) + ": " : "",
                intake.matched_workers(), " workers, ", c.steps, " steps (", is.queue_dropped,
                " dropped, ", is.lost_messages, " lost at workers), memory ", learner.memory().size(), ", updates: ",
                c.slam_updates, " SLAM (", c.steps > 0 ? static_cast<double>(c.slam_updates) / c.steps : 0.0,
                "/step, target ", config.learner.slam_updates / config.learner.slam_per_steps, "), ",
                c.local_updates, " local, ", c.ppo_updates, " PPO, weights v", c.version, ", net ",
                static_cast<int>(100 * learner.network_seconds() / std::max(1e-9, since(t0))), "% of wall");
    }
  }
  record();
  checkpoint();
  if (lead) write_html_report(dir);
  if (lost) {
    throw Error(std::string(lost->what()) + "; this rank's checkpoint is " + ckpt.string() +
                ": restart every rank with --resume");
  }
  TrainerRunResult r;
  r.counters = learner.counters();
  r.intake = intake.stats();
  r.wall_s = since(t0);
  r.network_s = learner.network_seconds();
  log::info("trainer", "stopped after ", static_cast<int>(r.wall_s), " s: checkpoint ", ckpt.string(),
            lead ? ", report " + (dir / "report.html").string() : std::string());
  return r;
}

}  // namespace ans::trainer
