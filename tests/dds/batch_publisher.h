#pragma once
// Test helper: writes an ObservationBatch of `envs` environments every 20 ms on its own thread until stop() or
// destruction. A reader that matches the writer later still gets one of them (matching is not symmetric in time,
// and a VOLATILE sample a reader gets before it knows the writer is not delivered).
#include <atomic>
#include <chrono>
#include <cstdint>
#include <thread>

#include "dds/endpoint.h"
#include "idl/stepPubSubTypes.h"

namespace ans::test {

class BatchPublisher {
 public:
  BatchPublisher(dds::Writer<msg::ObservationBatchPubSubType>& writer, std::size_t envs)
      : thread_([this, &writer, envs] {
          msg::ObservationBatch batch;
          batch.worker("any");
          batch.envs().resize(envs);
          for (std::uint64_t i = 1; running_.load(); ++i) {
            batch.request_id(i);
            writer.write(batch);
            std::this_thread::sleep_for(std::chrono::milliseconds(20));
          }
        }) {}
  ~BatchPublisher() { stop(); }
  BatchPublisher(const BatchPublisher&) = delete;
  BatchPublisher& operator=(const BatchPublisher&) = delete;
  void stop() {
    running_.store(false);
    if (thread_.joinable()) thread_.join();
  }

 private:
  std::atomic<bool> running_{true};
  std::thread thread_;
};

}  // namespace ans::test
