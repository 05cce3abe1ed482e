// `ans bench`: the group of throughput benchmarks (render, sim, dds, ...); each lives in its own cmd_bench_*.cpp.
#include "apps/ans/commands.h"

namespace ans::cli {

CLI::App& bench_command(CLI::App& app) {
  // Every benchmark registers under the same group, in whatever order main() adds them.
  const auto found = app.get_subcommands([](CLI::App* sub) { return sub->get_name() == "bench"; });
  if (!found.empty()) return *found.front();
  CLI::App* bench = app.add_subcommand("bench", "Throughput benchmarks; each prints one JSON object");
  bench->require_subcommand(1);
  return *bench;
}

}  // namespace ans::cli
