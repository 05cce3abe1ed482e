#include "dds/shm_cleanup.h"

#include <fcntl.h>
#include <semaphore.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include <cstdlib>
#include <exception>
#include <fstream>
#include <mutex>
#include <set>
#include <utility>

#include "common/log.h"

namespace ans::dds {
namespace fs = std::filesystem;

namespace {

bool starts_with(const std::string& s, const char* prefix) { return s.rfind(prefix, 0) == 0; }
bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

// The names in `dir` that live processes map or hold open; this process's mappings of `own_locks` (the port
// mutexes the sweep holds) do not count.
std::set<std::string> names_in_use(const fs::path& dir, bool ignore_self, const std::set<std::string>& own_locks = {}) {
  std::set<std::string> out;
  const std::string prefix = dir.string() + "/";
  auto add = [&](std::string path) {
    if (ends_with(path, " (deleted)")) path.resize(path.size() - 10);
    if (path.rfind(prefix, 0) == 0) out.insert(path.substr(prefix.size()));
  };
  const std::string self = std::to_string(::getpid());
  std::error_code ec;
  for (const auto& p : fs::directory_iterator("/proc", ec)) {
    const std::string pid = p.path().filename().string();
    if (pid.empty() || pid.find_first_not_of("0123456789") != std::string::npos) continue;
    if (ignore_self && pid == self) continue;
    const bool is_self = pid == self;
    auto add_unless_own_lock = [&](const std::string& path) {
      if (is_self && !own_locks.empty() && path.rfind(prefix, 0) == 0 &&
          own_locks.count(path.substr(prefix.size())) > 0)
        return;
      add(path);
    };
    std::ifstream maps(p.path() / "maps");
    for (std::string line; std::getline(maps, line);) {
      if (const auto at = line.find(prefix); at != std::string::npos) add_unless_own_lock(line.substr(at));
    }
    std::error_code fd_ec;
    for (const auto& fd : fs::directory_iterator(p.path() / "fd", fd_ec)) {
      std::error_code link_ec;
      const fs::path target = fs::read_symlink(fd.path(), link_ec);
      if (!link_ec) add_unless_own_lock(target.string());
    }
  }
  return out;
}

// Fast DDS opens (or creates, or resets) a port segment only while it holds the port's named mutex, a POSIX
// semaphore (SharedMemGlobal::open_port_internal: "fastrtps_port<N>_mutex", the file sem.fastrtps_port<N>_mutex).
// Held by the sweep too, no process can be between opening a dead port and mapping it while the sweep decides.
class PortLocks {
 public:
  // Locks the mutex of port group `owner` ("fastrtps_port<N>"); false when another holds it longer than a moment
  // (a process is opening that port: the group is in use). A port without a mutex file needs no lock.
  bool lock(const std::string& owner) {
    const std::string name = "/" + owner + "_mutex";
    sem_t* sem = ::sem_open(name.c_str(), 0);
    if (sem == SEM_FAILED) return true;
    timespec until{};
    ::clock_gettime(CLOCK_REALTIME, &until);
    until.tv_nsec += 200'000'000;
    if (until.tv_nsec >= 1'000'000'000) {
      until.tv_sec += 1;
      until.tv_nsec -= 1'000'000'000;
    }
    if (::sem_timedwait(sem, &until) != 0) {
      ::sem_close(sem);
      return false;
    }
    held_.push_back(sem);
    names_.insert("sem." + owner + "_mutex");
    return true;
  }
  const std::set<std::string>& names() const { return names_; }
  ~PortLocks() {
    for (sem_t* sem : held_) {
      ::sem_post(sem);
      ::sem_close(sem);
    }
  }

 private:
  std::vector<sem_t*> held_;
  std::set<std::string> names_;
};

// The data file a lock / mutex file belongs to ("fastrtps_x_el" -> "fastrtps_x", "sem.fastrtps_port7_mutex" ->
// "fastrtps_port7"); the name itself otherwise.
std::string owner_of(std::string name) {
  if (starts_with(name, "sem.")) name = name.substr(4);
  for (const char* suffix : {"_el", "_mutex"}) {
    if (ends_with(name, suffix)) return name.substr(0, name.size() - std::string(suffix).size());
  }
  return name;
}

}  // namespace

bool is_fast_dds_shm_name(const std::string& name) {
  const std::string n = starts_with(name, "sem.") ? name.substr(4) : name;
  return starts_with(n, "fastrtps_") || starts_with(n, "fast_datasharing_");
}

ShmSweep sweep_dead_shm(const ShmSweepOptions& options) {
  ShmSweep sweep;
  std::vector<std::string> candidates;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(options.dir, ec)) {
    const std::string name = e.path().filename().string();
    if (is_fast_dds_shm_name(name) && (options.only.empty() || options.only.count(name) > 0))
      candidates.push_back(name);
  }
  if (candidates.empty()) return sweep;
  const std::set<std::string> in_use = names_in_use(options.dir, options.ignore_self);
  // A file's group (data file, its lock file, its mutex) lives while any of them is in use.
  std::set<std::string> live_groups;
  for (const std::string& name : in_use)
    if (is_fast_dds_shm_name(name)) live_groups.insert(owner_of(name));
  const auto now = std::chrono::system_clock::now();
  std::vector<std::pair<std::string, std::uint64_t>> dead;  // name, bytes
  for (const std::string& name : candidates) {
    if (live_groups.count(owner_of(name)) > 0) {
      ++sweep.in_use;
      continue;
    }
    const fs::path path = options.dir / name;
    struct stat st {};
    if (::lstat(path.c_str(), &st) != 0) continue;  // gone meanwhile
    if (st.st_uid != ::geteuid()) {
      ++sweep.foreign;
      continue;
    }
    const auto changed = std::chrono::system_clock::from_time_t(std::max(st.st_mtim.tv_sec, st.st_ctim.tv_sec));
    if (now - changed < options.min_age) {
      ++sweep.too_young;
      continue;
    }
    dead.push_back({name, static_cast<std::uint64_t>(st.st_size)});
  }
  if (dead.empty()) return sweep;
  // Again, right before removing, with the dead ports' mutexes held: a process that started meanwhile may have
  // opened a dead port to reuse it; one that is opening one now holds its mutex (and the group is kept).
  PortLocks locks;
  std::set<std::string> busy;
  if (!options.dry_run) {
    std::set<std::string> owners;
    for (const auto& [name, bytes] : dead) owners.insert(owner_of(name));
    for (const std::string& owner : owners)
      if (owner.rfind("fastrtps_port", 0) == 0 && !locks.lock(owner)) busy.insert(owner);
  }
  std::set<std::string> still =
      options.dry_run ? in_use : names_in_use(options.dir, options.ignore_self, locks.names());
  still.insert(busy.begin(), busy.end());
  std::set<std::string> live_now;
  for (const std::string& name : still)
    if (is_fast_dds_shm_name(name)) live_now.insert(owner_of(name));
  for (const auto& [name, bytes] : dead) {
    if (live_now.count(owner_of(name)) > 0) {
      ++sweep.in_use;
      continue;
    }
    if (!options.dry_run && ::unlink((options.dir / name).c_str()) != 0) continue;
    sweep.removed.push_back(name);
    sweep.removed_bytes += bytes;
  }
  return sweep;
}

void sweep_dead_shm_once() {
  static std::once_flag once;
  std::call_once(once, [] {
    try {
      const ShmSweep s = sweep_dead_shm();
      if (!s.removed.empty()) {
        log::info("dds", "removed ", s.removed.size(), " shared-memory files (",
                  static_cast<double>(s.removed_bytes) / (1 << 20), " MiB) that dead processes left in /dev/shm");
      }
    } catch (const std::exception& e) {
      log::warn("dds", "could not sweep /dev/shm: ", e.what());
    }
  });
}

namespace {
std::terminate_handler g_previous_terminate = nullptr;
std::once_flag g_terminate_once;

[[noreturn]] void terminate_sweep() {
  try {
    ShmSweepOptions o;
    o.min_age = std::chrono::seconds(0);
    o.ignore_self = true;
    sweep_dead_shm(o);
  } catch (...) {
  }
  if (g_previous_terminate != nullptr) g_previous_terminate();
  std::abort();
}
}  // namespace

void install_terminate_sweep() {
  std::call_once(g_terminate_once, [] { g_previous_terminate = std::set_terminate(terminate_sweep); });
}

}  // namespace ans::dds
