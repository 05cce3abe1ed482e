// ans: simulation-plus-training server for embodied exploration (Active Neural SLAM style).
#include <cstdio>
#include <exception>
#include <string>
#include <string_view>

#include "apps/ans/commands.h"
#include "common/error.h"
#include "common/log.h"
#include "common/process.h"
#include "dds/shm_cleanup.h"

namespace ans::cli {

void add_version_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("version", "Print the ans version");
  cmd->callback([] { std::printf("ans 0.1.0\n"); });
}

// The processes that run network math (LibTorch / OpenBLAS on libgomp): the trainer and `--policy ans` agents. Only
// they get the OpenMP wait policy, since the re-exec costs every other command a second start-up (~0.4 s here, most
// of it loading LibTorch).
bool runs_networks(int argc, char** argv) {
  for (int i = 1; i < argc; ++i) {
    const std::string_view a = argv[i];
    if (a == "trainer" || a == "--policy=ans") return true;
    if (a == "--policy" && i + 1 < argc && std::string_view(argv[i + 1]) == "ans") return true;
  }
  return false;
}

}  // namespace ans::cli

int main(int argc, char** argv) {
  if (ans::cli::runs_networks(argc, argv)) ans::reexec_with_passive_omp(argv);
  // An exception nobody caught skips every destructor: its shared memory goes first (dds/shm_cleanup.h).
  ans::dds::install_terminate_sweep();
  CLI::App app{"ans: headless simulation-plus-training server for embodied exploration and navigation"};
  app.require_subcommand(1);
  std::string log_level = "info";
  app.add_option("--log-level", log_level, "debug|info|warn|error|off")->capture_default_str();
  app.parse_complete_callback([&] { ans::log::set_level(ans::log::parse_level(log_level)); });

  ans::cli::add_version_command(app);
  ans::cli::add_scenes_command(app);
  ans::cli::add_bench_render_command(app);
  ans::cli::add_discovery_command(app);
  ans::cli::add_shm_command(app);
  ans::cli::add_explore_command(app);
  ans::cli::add_bench_sim_command(app);
  ans::cli::add_bench_agent_command(app);
  ans::cli::add_calib_command(app);
  ans::cli::add_server_command(app);
  ans::cli::add_agent_command(app);
  ans::cli::add_eval_command(app);
  ans::cli::add_bench_dds_command(app);
  ans::cli::add_results_command(app);
#ifdef ANS_WITH_TRAINER
  ans::cli::add_trainer_command(app);
#endif

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const ans::Error& e) {
    std::fprintf(stderr, "ans: error: %s\n", e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "ans: internal error: %s\n", e.what());
    return 2;
  }
  return 0;
}
