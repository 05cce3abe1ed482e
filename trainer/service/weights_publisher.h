#pragma once
// The trainer's weight broadcast: each model's blob in 256 KiB WeightsChunks (idl/weights.idl) on ans_weights,
// RELIABLE + TRANSIENT_LOCAL with a 1024-chunk history, so a worker that joins later gets the latest version of
// every model. Plain C++ header (pimpl).
#include <cstdint>
#include <memory>
#include <string>

namespace ans::dds {
class Participant;
}

namespace ans::trainer {

class WeightsPublisher {
 public:
  explicit WeightsPublisher(dds::Participant& participant);
  ~WeightsPublisher();
  WeightsPublisher(const WeightsPublisher&) = delete;
  WeightsPublisher& operator=(const WeightsPublisher&) = delete;

  // Writes every chunk; returns false when a write failed (logged). Versions must increase per model.
  bool publish(const std::string& model, std::uint64_t version, const std::string& blob);
  int matched() const;  // worker readers matched
  std::uint64_t bytes_sent() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace ans::trainer
