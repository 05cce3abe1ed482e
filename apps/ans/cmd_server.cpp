// `ans server`: hosts K environments over a scene pool and serves agent workers and eval clients over DDS
// (docs/DDS.md): assigns environments as workers join, steps a worker's environments when its batch arrives,
// publishes status every second, takes a dead worker's environments back within 2 s. SIGINT/SIGTERM end it cleanly.
#include <chrono>
#include <cstdio>
#include <memory>
#include <string>

#include "apps/ans/camera_options.h"
#include "apps/ans/commands.h"
#include "apps/ans/dataset_options.h"
#include "apps/ans/dds_options.h"
#include "common/error.h"
#include "common/log.h"
#include "dds/shutdown.h"
#include "server/service/dds_service.h"
#include "server/service/sim_host.h"

namespace ans::cli {
namespace {

struct ServerArgs {
  std::string scenes, name = "ans-server", motion_model = "locobot";
  int envs = 8, max_steps = 1000, threads = 0, max_envs_per_round = 64, coalesce_window_us = 0;
  std::uint64_t seed = 1;
  double noise_multiplier = 1.0;
  DdsOptions dds;
  ServerTransportOption transport;
  DatasetOptions data;
  CameraOptions camera;
};

// The pool: a generated split folder, or the scenes and episodes of a habitat-layout dataset.
service::EpisodeCatalog load_catalog(const ServerArgs& a) {
  require(a.scenes.empty() == a.data.given(), "server: give exactly one of --scenes DIR or --dataset FILE (with "
                                              "--scene-dir)");
  if (!a.data.given()) return service::EpisodeCatalog::load(a.scenes, a.seed);
  sim::Dataset d = sim::load_habitat_dataset(a.data.config("server", a.seed));
  std::printf("server: %zu episodes of %s over %zu scenes, %zu skipped\n", d.episodes.size(), a.data.dataset.c_str(),
              d.scenes.size(), d.skipped.size());
  return service::EpisodeCatalog::from_dataset(std::move(d), a.seed);
}

void run_server(const ServerArgs& a) {
  require(a.envs >= 1, "server: --envs must be >= 1");
  require(a.max_steps >= 1, "server: --max-steps must be >= 1");
  require(a.threads >= 0, "server: --threads must be >= 0");
  require(a.max_envs_per_round >= 1, "server: --max-envs-per-round must be >= 1");
  dds::ShutdownSignal signals;
  const motion::MotionModel model = motion::MotionModel::resolve(a.motion_model);
  const service::EpisodeCatalog catalog = load_catalog(a);
  sim::SimConfig sim_config;
  sim_config.max_steps = a.max_steps;
  sim_config.noise_multiplier = a.noise_multiplier;
  sim_config.render_threads = a.threads;
  a.camera.apply(sim_config.camera);
  service::SimHost host(sim_config, model, catalog, static_cast<std::size_t>(a.envs));

  service::ServiceConfig config;
  config.name = a.name;
  config.dds = a.dds.config(a.name, "server");
  config.pool.num_envs = static_cast<std::size_t>(a.envs);
  config.pool.scenes = catalog.scene_ids();
  config.camera_height_m = sim_config.camera.height_m;
  config.camera_hfov_deg = sim_config.camera.hfov_deg;
  config.shm_to_workers = a.transport.shm() && !a.dds.no_shm;
  config.observation_data_sharing = a.transport.observation_sharing();
  config.max_envs_per_round = static_cast<std::size_t>(a.max_envs_per_round);
  config.coalesce_window = std::chrono::microseconds(a.coalesce_window_us);
  service::DdsService service(config, &host);
  service.start();
  std::printf("server %s ready: %d envs over %zu scenes, domain %d, participant %s, %s to workers\n", a.name.c_str(),
              a.envs, catalog.scenes().size(), a.dds.domain, service.participant_id().c_str(),
              config.shm_to_workers ? "shm" : "udp");
  std::fflush(stdout);

  // Progress every 5 s on stderr; the service thread does the work.
  using Clock = std::chrono::steady_clock;
  auto last = Clock::now();
  std::uint64_t last_steps = 0;
  while (!dds::ShutdownSignal::wait_for(std::chrono::milliseconds(5000))) {
    const service::ServiceStats st = service.stats();
    const auto now = Clock::now();
    const double dt = std::chrono::duration<double>(now - last).count();
    log::info("server", st.workers, " workers, ", st.envs_assigned, "/", st.envs_total, " envs assigned, ", st.steps,
              " env steps (", static_cast<long long>((st.steps - last_steps) / dt), "/s), ", st.rejections,
              " rejected, ", st.coalesced_rounds, " of ", st.step_rounds, " steps coalesced");
    last = now;
    last_steps = st.steps;
  }
  // A planned shutdown hands the workers off: each is told its envs are taken back and rejoins another server at
  // once, instead of waiting out this server's lease (docs/DDS.md "Several servers").
  log::info("server", "signal ", dds::ShutdownSignal::signal_number(), ": handing off ", service.stats().workers,
            " workers, leaving");
  service.drain(std::chrono::milliseconds(1500));
  service.stop();
}

}  // namespace

void add_server_command(CLI::App& app) {
  auto args = std::make_shared<ServerArgs>();
  auto* cmd = app.add_subcommand("server", "Host environments and serve agent workers / eval clients over DDS");
  cmd->add_option("--scenes", args->scenes,
                  "a generated split folder with manifest.json (e.g. data/scenes/val), or any folder of meshes");
  args->data.add_to(*cmd);
  args->camera.add_to(*cmd);
  cmd->add_option("--envs", args->envs, "environments hosted (K)")->capture_default_str();
  cmd->add_option("--seed", args->seed, "seed of random starts and motion noise")->capture_default_str();
  cmd->add_option("--max-steps", args->max_steps, "steps per episode before done")->capture_default_str();
  cmd->add_option("--noise-multiplier", args->noise_multiplier, "scales actuation and odometry noise; 0 = none")
      ->capture_default_str();
  cmd->add_option("--motion-model", args->motion_model, "motion model JSON file, or a built-in: locobot|ideal")
      ->capture_default_str();
  cmd->add_option("--threads", args->threads, "render threads, 0 = all cores")->capture_default_str();
  cmd->add_option("--name", args->name,
                  "server name (status, participant): workers address it; give each server of a domain its own")
      ->capture_default_str();
  cmd->add_option("--max-envs-per-round", args->max_envs_per_round,
                  "queued step requests of several workers are stepped together, up to this many envs per step")
      ->capture_default_str();
  cmd->add_option("--coalesce-window-us", args->coalesce_window_us,
                  "wait up to this long for the other workers' requests before stepping (0 = never wait)")
      ->check(CLI::Range(0, 1000000))
      ->capture_default_str();
  args->dds.add_to(*cmd);
  args->transport.add_to(*cmd);
  cmd->callback([args] { run_server(*args); });
}

}  // namespace ans::cli
