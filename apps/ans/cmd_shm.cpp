// `ans shm clean`: removes the Fast DDS shared memory that dead processes left in /dev/shm (dds/shm_cleanup.h).
// Every ans process also does this once at its first participant; this is for an operator (a cron job, a node's
// epilogue) and for what the last processes of a node left.
#include <cstdio>
#include <memory>

#include "apps/ans/commands.h"
#include "dds/shm_cleanup.h"

namespace ans::cli {

void add_shm_command(CLI::App& app) {
  auto* shm = app.add_subcommand("shm", "Fast DDS shared memory in /dev/shm");
  shm->require_subcommand(1);
  auto* cmd = shm->add_subcommand(
      "clean", "Remove the Fast DDS files (segments, port segments, data-sharing pools) no live process uses");
  auto opts = std::make_shared<dds::ShmSweepOptions>();
  auto min_age_s = std::make_shared<int>(10);
  cmd->add_option("--min-age-s", *min_age_s, "keep files changed in the last S seconds (being created)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_flag("--dry-run", opts->dry_run, "list what would go, remove nothing");
  cmd->callback([opts, min_age_s] {
    opts->min_age = std::chrono::seconds(*min_age_s);
    const dds::ShmSweep s = dds::sweep_dead_shm(*opts);
    for (const std::string& name : s.removed)
      std::printf("%s %s\n", opts->dry_run ? "would remove" : "removed", name.c_str());
    std::printf("shm clean: %s %zu files (%.1f MiB) of dead processes; kept %zu in use, %zu younger than %d s, %zu "
                "of other users\n",
                opts->dry_run ? "would remove" : "removed", s.removed.size(),
                static_cast<double>(s.removed_bytes) / (1 << 20), s.in_use, s.too_young, *min_age_s, s.foreign);
  });
}

}  // namespace ans::cli
