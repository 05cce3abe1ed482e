#pragma once
// Data-parallel trainers: the ranks' group, LibTorch's c10d ProcessGroupGloo over TCP with a TCPStore rendezvous
// on rank 0 (`ans trainer --world-size N --rank R --rendezvous HOST:PORT`, docs/LEARNING.md "Data-parallel
// trainers"). Plain C++ header (pimpl): c10d and Gloo live in collective.cpp.
//
// Every call is a collective: all ranks make the same calls in the same order. A rank that dies makes the others'
// next call fail at once (the TCP connection resets); one that hangs (SIGSTOP, a partitioned host) makes it fail
// after `timeout_s`. Both throw ans::Error naming this rank and the cause.
#include <memory>
#include <string>
#include <vector>

namespace ans::trainer {

class GradientSync;

struct DistributedConfig {
  int world_size = 1;
  int rank = 0;
  std::string rendezvous = "127.0.0.1:29500";  // HOST:PORT of rank 0's store (rank 0 listens on PORT)
  double join_timeout_s = 300;                 // for all ranks to join
  double timeout_s = 300;                      // for each collective (a hung rank)
  // Network interface for Gloo's connections. Empty: GLOO_SOCKET_IFNAME when set, else the local address this
  // host uses to reach the rendezvous host (so a hostname that resolves to 127.0.1.1 does not bind loopback).
  std::string interface;
  bool enabled() const { return world_size > 1; }
  void validate() const;  // throws ans::Error naming the option
  std::string host() const;
  int port() const;
};

class Collective {
 public:
  // Blocks until all world_size ranks have joined; throws ans::Error after join_timeout_s.
  explicit Collective(const DistributedConfig& config);
  ~Collective();
  Collective(const Collective&) = delete;
  Collective& operator=(const Collective&) = delete;

  int rank() const;
  int world_size() const;
  void sum(std::vector<double>& values);         // in place: every rank ends with the sums
  void broadcast(std::string& bytes, int root);  // root's bytes replace everyone's
  GradientSync* gradient_sync();                 // averages gradients over the ranks (trainer/gradient_sync.h)

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace ans::trainer
