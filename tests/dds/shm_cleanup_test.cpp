// The sweep of dead Fast DDS shared memory (dds/shm_cleanup.h, issue 30), domain 217. A peer with SHM and
// data-sharing endpoints is killed with SIGKILL beside a live one that goes on publishing: the sweep removes every
// file only the dead one used (segment, lock files, port segments and their mutexes, data-sharing pools), keeps
// every file of the live one, and the live one still delivers over SHM to a newcomer afterwards. A file being
// created (not yet mapped, younger than the age guard) and files that are not Fast DDS's are kept.
#include "dds/shm_cleanup.h"

#include <gtest/gtest.h>
#include <fcntl.h>
#include <semaphore.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>
#include <thread>

#include "tests/dds/child_process.h"
#include "tests/dds/shm_files.h"

namespace ans::dds {
namespace {
namespace fs = std::filesystem;
using namespace std::chrono_literals;

bool exists(const std::string& name) { return fs::exists("/dev/shm/" + name); }

// A file some live process uses, or the lock file of one (a port a live peer sends to keeps its lock file, which
// only its dead listener held).
bool used(const std::string& f) {
  const std::set<std::string> in_use = test::shm_files_in_use();
  const bool lock = f.size() > 3 && f.compare(f.size() - 3, 3, "_el") == 0;
  return in_use.count(f) > 0 || (lock && in_use.count(f.substr(0, f.size() - 3)) > 0);
}

// Only files older than this are swept here: parallel tests create theirs meanwhile, and map them at once.
constexpr auto kAge = std::chrono::seconds(3);

TEST(ShmCleanup, TheKilledPeersFilesGoTheLiveOnesStayAndStillWork) {
  test::ChildProcess dead({ANS_DDS_PEER, "idle", "domain=217"});
  ASSERT_EQ(dead.line(), "ready");
  test::ChildProcess live({ANS_DDS_PEER, "publish", "domain=217"});
  ASSERT_EQ(live.line(), "ready");
  const std::set<std::string> dead_files = test::shm_files_of(dead.pid());
  const std::set<std::string> live_files = test::shm_files_of(live.pid());
  std::size_t dead_pools = 0, dead_ports = 0;
  for (const std::string& f : dead_files) {
    dead_pools += f.rfind("fast_datasharing_", 0) == 0 ? 1 : 0;
    dead_ports += f.rfind("fastrtps_port", 0) == 0 ? 1 : 0;
  }
  ASSERT_GT(dead_pools, 0u) << "the peer has no data-sharing pool: the test would prove less";
  ASSERT_GT(dead_ports, 0u) << "the peer listens on no SHM port: the test would prove less";
  EXPECT_EQ(dead.stop(SIGKILL), 128 + SIGKILL);
  for (const std::string& f : dead_files) EXPECT_TRUE(exists(f)) << f << ": SIGKILL should leave it behind";

  // The live peer keeps the dead one's pools mapped until its lease runs out; the sweep waits for nobody, it
  // takes what is dead when it runs. Until then (and then) it must keep everything the live one uses.
  std::set<std::string> left = dead_files;
  const auto t0 = std::chrono::steady_clock::now();
  while (std::chrono::steady_clock::now() - t0 < 15s) {
    ShmSweepOptions o;
    o.min_age = kAge;
    sweep_dead_shm(o);
    // What the live peer maps now (it drops the dead one's segment and pools once it notices): none removed. A
    // removed file it still maps would read "NAME (deleted)" here.
    for (const std::string& f : test::shm_files_of(live.pid()))
      ASSERT_TRUE(exists(f)) << f << " of the live peer was removed";
    for (auto it = left.begin(); it != left.end();) it = exists(*it) ? std::next(it) : left.erase(it);
    // What may stay: what a live process uses too (the live peer maps the dead one's pools until its lease ends).
    bool only_shared = true;
    for (const std::string& f : left) only_shared = only_shared && used(f);
    if (only_shared) break;
    std::this_thread::sleep_for(200ms);
  }
  for (const std::string& f : left) EXPECT_TRUE(used(f)) << f << " of the dead peer stays, unused";
  // Each port's mutex (never mapped between uses) went with its dead port, and stays with a live one.
  for (const std::string& f : dead_files) {
    if (f.rfind("fastrtps_port", 0) != 0 || f.find("_el") != std::string::npos) continue;
    const std::string mutex = "sem." + f + "_mutex";
    if (live_files.count(f) == 0 && !exists(f)) {
      EXPECT_FALSE(exists(mutex)) << mutex;
    }
  }
  for (const std::string& f : test::shm_files_of(live.pid())) {
    if (f.rfind("fastrtps_port", 0) == 0 && f.find("_el") == std::string::npos) {
      EXPECT_TRUE(exists("sem." + f + "_mutex")) << "the live port " << f << " lost its mutex";
    }
  }

  // The live publisher still delivers to a newcomer on this host. A first newcomer takes the dead one's
  // participant id and so its port numbers (Fast DDS 2.9.1 reuses a dead listener's SHM port unreliably: its
  // v2.9.2 reworked that, "Refactor of regenerate_port"); the one checked listens on ports of its own.
  test::ChildProcess keeper({ANS_DDS_PEER, "idle", "domain=217"});
  ASSERT_EQ(keeper.line(), "ready");
  test::ChildProcess newcomer({ANS_DDS_PEER, "subscribe", "domain=217", "timeout_ms=10000"});
  EXPECT_EQ(newcomer.line(), "ready");
  EXPECT_EQ(newcomer.line(), "received 1");
  EXPECT_EQ(newcomer.wait(), 0);
  EXPECT_EQ(keeper.stop(SIGTERM), 0);
  EXPECT_EQ(live.stop(SIGTERM), 0);
}

TEST(ShmCleanup, KeepsAFileBeingCreatedAndWhatIsNotFastDds) {
  const std::string young = "fastrtps_ans_test_young_" + std::to_string(::getpid());
  const std::string other = "ans_test_not_fast_dds_" + std::to_string(::getpid());
  std::ofstream("/dev/shm/" + young) << "x";
  std::ofstream("/dev/shm/" + other) << "x";
  ShmSweepOptions o;
  o.min_age = std::chrono::seconds(60);
  o.dry_run = true;
  ShmSweep s = sweep_dead_shm(o);
  EXPECT_EQ(std::count(s.removed.begin(), s.removed.end(), young), 0);
  EXPECT_GE(s.too_young, 1u);
  EXPECT_TRUE(exists(young));
  // The age guard is what kept it: without it (and not dry) it goes, the other file never.
  o.min_age = std::chrono::seconds(0);
  o.dry_run = false;
  // Only our own names: a sweep with no age guard could take a parallel test's segment between create and map.
  o.only = {young, other};
  s = sweep_dead_shm(o);
  EXPECT_EQ(s.removed, std::vector<std::string>{young});
  EXPECT_FALSE(exists(young));
  EXPECT_TRUE(exists(other));
  EXPECT_FALSE(is_fast_dds_shm_name(other));
  EXPECT_TRUE(is_fast_dds_shm_name("sem.fastrtps_port7411_mutex"));
  EXPECT_TRUE(is_fast_dds_shm_name("fast_datasharing_01.0f.78_0.0.3.4"));
  fs::remove("/dev/shm/" + other);
}

// Fast DDS opens a port only while it holds the port's named mutex (a POSIX semaphore): while another holds it,
// the sweep keeps the whole group, and takes it once it is free.
TEST(ShmCleanup, AHeldPortMutexKeepsItsDeadPort) {
  const std::string port = "fastrtps_port9" + std::to_string(::getpid());
  const std::string mutex = "sem." + port + "_mutex";
  std::ofstream("/dev/shm/" + port) << "x";
  std::ofstream("/dev/shm/" + port + "_el");
  sem_t* sem = ::sem_open(("/" + port + "_mutex").c_str(), O_CREAT | O_EXCL, 0644, 1);
  ASSERT_NE(sem, SEM_FAILED);
  ASSERT_EQ(::sem_wait(sem), 0);  // as a process opening the port holds it
  ShmSweepOptions o;
  o.min_age = std::chrono::seconds(0);
  o.only = {port, port + "_el", mutex};
  // This process maps the semaphore (it holds it): so that the mapping alone does not keep the group, the holder
  // is taken to be another process here by looking only at the lock.
  o.ignore_self = true;
  ShmSweep s = sweep_dead_shm(o);
  EXPECT_TRUE(s.removed.empty()) << s.removed.size() << " removed while the port's mutex was held";
  EXPECT_TRUE(exists(port) && exists(port + "_el") && exists(mutex));
  ASSERT_EQ(::sem_post(sem), 0);
  ::sem_close(sem);
  s = sweep_dead_shm(o);
  EXPECT_EQ(s.removed.size(), 3u);
  EXPECT_FALSE(exists(port) || exists(port + "_el") || exists(mutex));
}

}  // namespace
}  // namespace ans::dds
