#pragma once
// Test helper: the /dev/shm files (Fast DDS SHM segments, their _el lock files, data-sharing pools) a process maps
// or holds open, and removal of those no live process uses any more (what a SIGKILLed participant leaves).
#include <sys/types.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>
#include <thread>

namespace ans::test {

// Names (without /dev/shm/) of the files process `pid` maps or has open.
inline std::set<std::string> shm_files_of(pid_t pid) {
  namespace fs = std::filesystem;
  std::set<std::string> out;
  const fs::path proc = fs::path("/proc") / std::to_string(pid);
  std::ifstream maps(proc / "maps");
  for (std::string line; std::getline(maps, line);) {
    if (const auto at = line.find("/dev/shm/"); at != std::string::npos) out.insert(line.substr(at + 9));
  }
  std::error_code ec;
  for (const auto& fd : fs::directory_iterator(proc / "fd", ec)) {
    const std::string target = fs::read_symlink(fd.path(), ec).string();
    if (!ec && target.rfind("/dev/shm/", 0) == 0) out.insert(target.substr(9));
  }
  return out;
}

// Every /dev/shm file some live process maps or holds open.
inline std::set<std::string> shm_files_in_use() {
  std::set<std::string> out;
  std::error_code ec;
  for (const auto& p : std::filesystem::directory_iterator("/proc", ec)) {
    const std::string name = p.path().filename().string();
    if (name.empty() || name.find_first_not_of("0123456789") != std::string::npos) continue;
    out.merge(shm_files_of(static_cast<pid_t>(std::stoi(name))));
  }
  return out;
}

// Removes those of `files` that still exist once no live process uses them, waiting up to `timeout` (peers keep
// a dead participant's pools mapped until its lease runs out, 3 s). Returns how many are left.
inline int remove_orphaned_shm_files(std::set<std::string> files, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    const std::set<std::string> in_use = shm_files_in_use();
    for (auto it = files.begin(); it != files.end();) {
      std::error_code ec;
      const std::string path = "/dev/shm/" + *it;
      if (!std::filesystem::exists(path, ec)) {
        it = files.erase(it);
      } else if (!in_use.count(*it) && std::filesystem::remove(path, ec)) {
        it = files.erase(it);
      } else {
        ++it;
      }
    }
    if (files.empty() || std::chrono::steady_clock::now() >= deadline) return static_cast<int>(files.size());
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
}

}  // namespace ans::test
