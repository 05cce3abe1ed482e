// `ans trainer`: collects rollouts from learning workers over DDS and trains the Neural SLAM module (supervised),
// the global policy (PPO) and the local policy (imitation); broadcasts versioned weights back and exports
// slam.pt / global.pt / local.pt into the run folder (docs/LEARNING.md "Trainer"). `ans trainer report --run DIR`
// rewrites the HTML report of a run (with `--eval NAME=DIR`: a comparison of `ans eval` reports).
// SIGINT/SIGTERM: checkpoint, report, clean exit.
#include <array>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "apps/ans/commands.h"
#include "apps/ans/dds_options.h"
#include "agent/networks/arch.h"
#include "agent/networks/pack.h"
#include "apps/ans/models.h"
#include "common/error.h"
#include "common/log.h"
#include "dds/shutdown.h"
#include "trainer/report.h"
#include "trainer/runtime.h"
#include "trainer/service/trainer_run.h"

namespace ans::cli {
namespace {

struct TrainerArgs {
  trainer::TrainerRunConfig run;
  std::string run_dir, init_weights, codec = "jpeg", mapper_input = "rgb";
  double memory_gb = 8.0;
  int threads = 0;
  std::string precision = "auto";
  bool no_slam = false, no_local = false, no_global = false, no_checkpoint_memory = false;
  std::string train_mode = "all";  // all | global
  DdsOptions dds;
};

void run(TrainerArgs& a) {
  trainer::TrainerRunConfig c = a.run;
  c.run_dir = a.run_dir;
  if (!a.init_weights.empty()) c.init_weights = resolve_weights(a.init_weights);
  require(a.memory_gb > 0, "trainer: --memory-gb must be positive");
  c.learner.memory.max_bytes = static_cast<std::size_t>(a.memory_gb * (1ull << 30));
  c.learner.memory.codec = trainer::parse_frame_codec(a.codec);
  c.learner.mapper_input = networks::parse_mapper_input(a.mapper_input);
  c.learner.train_slam = !a.no_slam, c.learner.train_local = !a.no_local, c.learner.train_global = !a.no_global;
  if (a.train_mode == "global") {
    require(!a.no_global, "trainer: --train-mode global with --no-global trains nothing");
    c.learner.train_slam = c.learner.train_local = false;
  }
  c.checkpoint_memory = !a.no_checkpoint_memory;
  c.dds = a.dds.config("ans-trainer", "trainer");
  c.validate();
  dds::ShutdownSignal signals;
  trainer::RuntimeConfig rc;
  rc.threads = a.threads;
  rc.precision = a.precision;
  trainer::init_runtime(rc);
  std::printf("trainer ready: run %s, arch %s, domain %d", c.run_dir.string().c_str(), c.learner.arch.c_str(),
              a.dds.domain);
  if (c.distributed.enabled())
    std::printf(", rank %d of %d at %s", c.distributed.rank, c.distributed.world_size, c.distributed.rendezvous.c_str());
  std::printf("\n");
  std::fflush(stdout);
  const trainer::TrainerRunResult r = trainer::run_trainer(c, [] { return dds::ShutdownSignal::requested(); });
  std::printf("trainer done: %llu env steps, %llu SLAM / %llu local / %llu PPO updates, weights v%llu, %.0f s\n",
              static_cast<unsigned long long>(r.counters.steps), static_cast<unsigned long long>(r.counters.slam_updates),
              static_cast<unsigned long long>(r.counters.local_updates),
              static_cast<unsigned long long>(r.counters.ppo_updates), static_cast<unsigned long long>(r.counters.version),
              r.wall_s);
}

}  // namespace

void add_trainer_command(CLI::App& app) {
  auto a = std::make_shared<TrainerArgs>();
  auto& l = a->run.learner;
  auto* cmd = app.add_subcommand("trainer", "Train the SLAM, global and local networks from workers' rollouts over DDS");
  cmd->add_option("--run", a->run_dir, "run folder: checkpoint/, metrics.jsonl/.csv, report.html, slam/global/local.pt");
  cmd->add_option("--arch", l.arch, "network sizes: paper|small|tiny")->capture_default_str();
  cmd->add_flag("--resume", a->run.resume, "continue the run's checkpoint exactly");
  cmd->add_option("--mapper-input", a->mapper_input,
                  "rgb: the mapper network learns the map from RGB (the reference); depth: the workers' depth "
                  "projections are the map and only the pose estimator learns (a deviation; workers need the same "
                  "--mapper-input)")
      ->check(CLI::IsMember({"rgb", "depth"}))
      ->capture_default_str();
  cmd->add_option("--init-weights", a->init_weights,
                  "start a new run from slam.pt, global.pt, local.pt in this folder (a finished run, or a shipped "
                  "model's name, e.g. ans-small); optimisers start fresh");
  cmd->add_option("--seconds", a->run.seconds, "stop after S seconds (0: until SIGINT/SIGTERM)")->capture_default_str();
  cmd->add_option("--seed", l.seed, "seed of the networks' initialisation and memory sampling")->capture_default_str();
  cmd->add_option("--threads", a->threads, "LibTorch threads, 0 = all cores")->capture_default_str();
  cmd->add_option("--precision", a->precision,
                  "network math fp32|bf16|auto (auto = bf16 mixed precision on CPUs with AMX-BF16; docs/LEARNING.md)")
      ->check(CLI::IsMember({"fp32", "bf16", "auto"}))
      ->capture_default_str();
  cmd->add_option("--slam-updates", l.slam_updates, "SLAM updates per --slam-per-steps env steps received")
      ->capture_default_str();
  cmd->add_option("--slam-per-steps", l.slam_per_steps, "see --slam-updates (reference: 10 per 72)")->capture_default_str();
  cmd->add_option("--slam-batch", l.slam_batch, "SLAM batch size")->capture_default_str();
  // Learning rates: the reference's by default; higher ones are a deviation for short CPU runs (docs/LEARNING.md).
  cmd->add_option("--slam-lr", l.slam_lr, "Adam learning rate of the SLAM module (reference 1e-4)")->capture_default_str();
  cmd->add_option("--local-lr", l.local_lr, "Adam learning rate of the local policy (reference 1e-4)")
      ->capture_default_str();
  cmd->add_option("--ppo-lr", l.ppo_lr, "Adam learning rate of the global policy (reference 2.5e-5)")->capture_default_str();
  cmd->add_option("--max-credit", l.max_credit, "SLAM updates of credit kept at most (excess dropped, counted)")
      ->capture_default_str();
  cmd->add_option("--slam-min-samples", l.slam_min_samples, "no SLAM update before the memory holds this many")
      ->capture_default_str();
  cmd->add_option("--memory-capacity", l.memory.capacity, "SLAM memory samples (FIFO)")->capture_default_str();
  cmd->add_option("--memory-gb", a->memory_gb, "SLAM memory bytes bound, GiB")->capture_default_str();
  cmd->add_option("--frame-codec", a->codec, "SLAM memory frames: jpeg|png|raw")->capture_default_str();
  cmd->add_option("--jpeg-quality", l.memory.jpeg_quality, "JPEG quality of stored frames")->capture_default_str();
  cmd->add_option("--local-steps", l.local_steps, "imitation sequence length (GRU back-propagation)")->capture_default_str();
  cmd->add_option("--local-batch", l.local_batch, "sequences per imitation update")->capture_default_str();
  cmd->add_option("--ppo-steps", l.ppo_steps, "global decisions per PPO column")->capture_default_str();
  cmd->add_option("--ppo-envs", l.ppo_envs, "columns per PPO update")->capture_default_str();
  cmd->add_option("--ppo-epochs", l.ppo_epochs, "PPO epochs per update")->capture_default_str();
  cmd->add_option("--max-staleness", l.max_staleness, "drop PPO columns acted before more than this many global-policy changes")
      ->capture_default_str();
  cmd->add_option("--obstacle-pos-weight", l.obstacle_pos_weight,
                  "weight of obstacle cells in the obstacle BCE (1 = the reference's plain BCE; >1 a deviation for "
                  "short runs, docs/LEARNING.md)")
      ->capture_default_str();
  cmd->add_option("--heldout-every", l.heldout_every, "every k-th SLAM pair is held out for IoU/F1 (0: none)")
      ->capture_default_str();
  cmd->add_option("--broadcast-every", a->run.broadcast_every, "updates between weight broadcasts")->capture_default_str();
  cmd->add_option("--broadcast-every-s", a->run.broadcast_every_s, "seconds between weight broadcasts")
      ->capture_default_str();
  cmd->add_option("--checkpoint-every", a->run.checkpoint_every, "updates between checkpoints")->capture_default_str();
  cmd->add_flag("--no-checkpoint-memory", a->no_checkpoint_memory, "leave the SLAM memory out of checkpoints");
  cmd->add_option("--metrics-every-s", a->run.metrics_every_s, "seconds between metrics records")->capture_default_str();
  cmd->add_option("--queue-steps", a->run.intake.max_steps, "step samples queued at most (excess dropped, counted)")
      ->capture_default_str();
  auto& dp = a->run.distributed;
  cmd->add_option("--world-size", dp.world_size,
                  "data-parallel trainers: the number of ranks (each reads every worker and trains its share of the "
                  "episodes; gradients averaged over the ranks; docs/LEARNING.md \"Data-parallel trainers\")")
      ->capture_default_str();
  cmd->add_option("--rank", dp.rank, "this trainer's rank, 0..world-size-1 (rank 0 broadcasts weights, writes --run)")
      ->capture_default_str();
  cmd->add_option("--rendezvous", dp.rendezvous, "HOST:PORT where rank 0 listens for the other ranks")
      ->capture_default_str();
  cmd->add_option("--dp-join-timeout-s", dp.join_timeout_s, "seconds to wait for all ranks to join")
      ->capture_default_str();
  cmd->add_option("--dp-timeout-s", dp.timeout_s,
                  "seconds one collective waits for the other ranks (a hung rank stops the run after this)")
      ->capture_default_str();
  cmd->add_option("--dp-interface", dp.interface,
                  "network interface for the ranks' connections (default: GLOO_SOCKET_IFNAME, else the route to "
                  "the rendezvous host)");
  cmd->add_option("--train-mode", a->train_mode,
                  "all, or global: the global-policy training mode (PPO only, on the decisions of workers run with "
                  "`ans agent --train --train-mode global`; the same as --no-slam --no-local)")
      ->check(CLI::IsMember({"all", "global"}))
      ->capture_default_str();
  cmd->add_flag("--no-slam", a->no_slam, "do not train the SLAM module");
  cmd->add_flag("--no-local", a->no_local, "do not train the local policy");
  cmd->add_flag("--no-global", a->no_global, "do not train the global policy");
  a->dds.add_to(*cmd);

  auto report_dir = std::make_shared<std::string>();
  auto report_evals = std::make_shared<std::vector<std::string>>();
  auto* report = cmd->add_subcommand("report", "Write RUN/report.html from RUN/metrics.jsonl");
  report->add_option("--run", *report_dir, "run folder")->required();
  report->add_option("--eval", *report_evals,
                     "NAME=DIR: an `ans eval --report DIR` to compare (repeatable; e.g. ans=out/eval-ans fbe=...)");
  report->callback([report_dir, report_evals] {
    std::vector<trainer::EvalLink> evals;
    for (const auto& e : *report_evals) evals.push_back(trainer::parse_eval_link(e));
    std::printf("%s\n", trainer::write_html_report(*report_dir, evals).string().c_str());
  });
  auto pack_args = std::make_shared<std::array<std::string, 3>>();  // arch, in, out
  (*pack_args)[0] = "small";
  auto* pack = cmd->add_subcommand("pack", "Re-save a weights folder with fp16 tensors (shipped models, models/NAME)");
  pack->add_option("--arch", (*pack_args)[0], "network sizes: paper|small|tiny")->capture_default_str();
  pack->add_option("--weights", (*pack_args)[1], "folder with slam.pt, global.pt, local.pt (and slam_pose.json)")
      ->required();
  pack->add_option("--out", (*pack_args)[2], "output folder")->required();
  pack->callback([pack_args] {
    networks::pack_weights_dir((*pack_args)[0], (*pack_args)[1], (*pack_args)[2]);
    std::printf("%s: slam.pt, global.pt, local.pt in fp16\n", (*pack_args)[2].c_str());
  });
  cmd->require_subcommand(0, 1);
  cmd->callback([a, cmd, report, pack] {
    if (report->parsed() || pack->parsed()) return;
    require(!a->run_dir.empty(), "trainer: --run is required");
    run(*a);
  });
}

}  // namespace ans::cli
