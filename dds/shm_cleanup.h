#pragma once
// Fast DDS's shared memory, left behind by processes that died without deleting their participants (kill -9, a
// crash, the OOM killer): SHM transport segments (fastrtps_<id> and its fastrtps_<id>_el lock file), port segments
// (fastrtps_port<N>, _el, sem.fastrtps_port<N>_mutex) and data-sharing pools (fast_datasharing_*). Fast DDS 2.9's
// own `fastdds shm clean` keeps port segments and data-sharing pools (measured: it removed none of a soak's
// leftovers), so on a node whose workers restart for weeks they fill RAM.
//
// A file is dead when no live process maps it or holds it open (every /proc/<pid>/maps and fd/ is read), it
// belongs to this user, and it was not changed in the last `min_age` (a segment being created is not mapped yet).
// Processes whose /proc entries this user cannot read (other users') are taken not to use this user's files.
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <set>
#include <string>
#include <vector>

namespace ans::dds {

struct ShmSweepOptions {
  std::filesystem::path dir = "/dev/shm";
  std::chrono::seconds min_age{10};
  bool dry_run = false;  // list, remove nothing
  bool ignore_self = false;  // this process's own mappings do not count (a process on its way out)
  std::set<std::string> only;  // only these names (tests); empty = every Fast DDS file
};

struct ShmSweep {
  std::vector<std::string> removed;  // names (without the folder)
  std::uint64_t removed_bytes = 0;
  std::size_t in_use = 0;   // Fast DDS files some live process uses: kept
  std::size_t too_young = 0;  // unused, but changed within min_age: kept
  std::size_t foreign = 0;  // another user's: kept
};

// Whether `name` is one of the Fast DDS shared-memory files above.
bool is_fast_dds_shm_name(const std::string& name);

// Removes the dead Fast DDS files in options.dir.
ShmSweep sweep_dead_shm(const ShmSweepOptions& options = {});

// Once per process, at the first participant (dds::Participant): removes what dead processes left, logs a line
// when it removed anything. Never throws (a sweep that fails only logs).
void sweep_dead_shm_once();

// std::terminate (an exception nobody caught, on any thread) ends a process without its destructors: this handler
// first removes the files only this process uses (its own segment, ports only it listens on), then chains to the
// previous handler. Installed by `ans` main; safe to call more than once.
void install_terminate_sweep();

}  // namespace ans::dds
