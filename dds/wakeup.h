#pragma once
// A counter + condition variable: DDS listener threads notify(), one service thread waits. Lets one thread
// serve several readers without polling.
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <mutex>

namespace ans::dds {

class Wakeup {
 public:
  void notify() {
    {
      std::lock_guard lock(mutex_);
      ++count_;
    }
    cv_.notify_all();
  }
  // Waits until the count differs from `seen` or the timeout passes; returns the current count.
  std::uint64_t wait_for(std::uint64_t seen, std::chrono::microseconds timeout) {
    std::unique_lock lock(mutex_);
    cv_.wait_for(lock, timeout, [&] { return count_ != seen; });
    return count_;
  }
  std::uint64_t count() const {
    std::lock_guard lock(mutex_);
    return count_;
  }

 private:
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  std::uint64_t count_ = 0;
};

}  // namespace ans::dds
