#pragma once
// Each subcommand group registers itself on the root app; main() is the only place that catches ans::Error.
#include <CLI/CLI.hpp>

namespace ans::cli {

void add_version_command(CLI::App& app);
CLI::App& bench_command(CLI::App& app);  // the `bench` group (cmd_bench.cpp); created on first use
void add_bench_render_command(CLI::App& app);

void add_scenes_command(CLI::App& app);  // cmd_scenes.cpp: scenes generate|info
void add_scenes_episodes_command(CLI::App& scenes);  // cmd_scenes_dataset.cpp: scenes episodes|check
void add_discovery_command(CLI::App& app);  // cmd_discovery.cpp: DDS discovery server
void add_shm_command(CLI::App& app);        // cmd_shm.cpp: shm clean (Fast DDS files of dead processes)
void add_calib_command(CLI::App& app);  // cmd_calib.cpp: calib compare|diagnose|fit|simulate

void add_explore_command(CLI::App& app);     // cmd_explore.cpp: explore (FBE / random / PointGoal episodes)
void add_results_command(CLI::App& app);     // cmd_results.cpp: results (Cov / %Cov tables with intervals)
void add_bench_sim_command(CLI::App& app);   // cmd_bench_sim.cpp: bench sim (env steps/s vs render-only)
void add_bench_agent_command(CLI::App& app);  // cmd_bench_agent.cpp: bench agent (agent side vs simulator)

void add_server_command(CLI::App& app);  // cmd_server.cpp: host environments over DDS
void add_agent_command(CLI::App& app);   // cmd_agent.cpp: a worker running the policy stack over DDS
void add_eval_command(CLI::App& app);    // cmd_eval.cpp: evaluate named episodes through a server, HTML report
void add_bench_dds_command(CLI::App& app);  // cmd_bench_dds.cpp: bench dds (steps/s through DDS, round trip)

void add_trainer_command(CLI::App& app);  // cmd_trainer.cpp: trainer (with LibTorch only, ANS_WITH_TRAINER)

}  // namespace ans::cli
