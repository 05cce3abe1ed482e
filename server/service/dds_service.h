#pragma once
// The server side of the ans DDS protocol: applies sessions, the env pool and request validation to the DDS
// traffic, and hands valid batches to the simulator seam. One service thread; DDS listener threads only queue.
// The service thread steps every step request queued at a wake-up together (one simulator step over all their
// environments, SimulatorSeam::step_coalesced), then sends each worker its own batch.
// No Fast DDS or generated headers here (pimpl).
#include <chrono>
#include <cstdint>
#include <memory>
#include <string>

#include "dds/config.h"
#include "server/service/env_pool.h"
#include "server/service/sessions.h"
#include "server/service/simulator_seam.h"

namespace ans::service {

struct ServiceConfig {
  std::string name = "ans-server";
  dds::DdsConfig dds;
  EnvPoolConfig pool;
  SessionConfig sessions;
  std::chrono::milliseconds status_period{1000};  // ServerStatus publication period
  double camera_height_m = 1.25, camera_hfov_deg = 90.0;  // the simulator's camera, published in the status
  // The server's participant talks UDP only (no shared-memory transport, no data-sharing) unless this is set.
  // Measured (docs/DDS.md, tests/agent/worker/slow_worker_test.cpp): with SHM, one SIGSTOPped worker stalled
  // every other worker's observations until its lease ran out; over UDP a stalled reader's full socket buffer
  // only drops its own packets (RELIABLE repairs them), so nobody waits on it. So server <-> worker / eval
  // traffic is UDP, also on one host; true restores SHM + data-sharing (only where no reader can stall or die).
  bool shm_to_workers = false;
  // Each worker's observation batches by data-sharing (the writer serialises into a pool in /dev/shm that the
  // worker's reader maps: no fragments, no UDP sends) where Fast DDS allows it: both on one host, the worker's
  // participant allows data-sharing, no DDS Security. Off by default since issue 15: a server killed while it
  // holds the pool's interprocess notification mutex aborts its same-host workers (Fast DDS 2.9's reader listener
  // throws boost's lock timeout, std::terminate; seen 1 in 12 kill -9 runs under load), and a worker must outlive
  // its server. On: ~8% more env steps/s on one host (docs/BENCHMARKS.md). `--data-sharing`, or `--transport shm`.
  bool observation_data_sharing = false;
  // Step requests already queued from several workers are stepped together in one simulator step (one render
  // batch) of at most this many environments; more wait for the next round. Never waits for requests to arrive.
  std::size_t max_envs_per_round = 64;
  // Optional: after the first step request of a round, wait up to this long for the other joined workers' requests
  // (stops early once every worker has one queued). 0 (default) = never wait: a lone worker's latency is unchanged.
  // An idle or stopped worker makes every round wait the full window, so keep it 0 unless all workers step.
  std::chrono::microseconds coalesce_window{0};
  void validate() const;                          // throws ans::Error
};

// Where a step request's time goes on the server, summed over the step requests served (microseconds). Transit
// uses the SampleInfo timestamps (system clock: meaningful on one host).
struct StageTotals {
  std::uint64_t requests = 0;
  double request_transit_us = 0;  // worker's write() -> the server's reader has it
  double queued_us = 0;           // in the reader -> taken by the service thread
  double step_us = 0;             // simulate + render + fill the batch (= the batch's step_time_us)
  double publish_us = 0;          // observations write(): serialize + hand to the transport
};

struct ServiceStats {
  std::size_t envs_total = 0;
  std::size_t envs_free = 0;
  std::size_t envs_assigned = 0;
  std::size_t workers = 0;
  std::uint64_t steps = 0;       // environment steps served
  std::uint64_t rejections = 0;  // requests answered with an ErrorReply
  std::uint64_t addressed_elsewhere = 0;  // requests / controls addressed to another server, ignored
  bool draining = false;                  // drain() was called: joins refused, workers handed off
  StageTotals stages;
  // Simulator steps that served step requests, and those of them that served several workers' requests at once
  // (coalesced: one Simulator::step for all of them), with the requests they served.
  std::uint64_t step_rounds = 0;
  std::uint64_t coalesced_rounds = 0;
  std::uint64_t coalesced_requests = 0;
  // One ObservationBatch writer per joined worker, on the worker's own topic; the readers they matched (one per
  // worker: nobody else is sent a worker's batches).
  std::size_t observation_writers = 0;
  std::size_t observation_readers = 0;
};

class DdsService {
 public:
  // `simulator` may be null (not connected yet): step / reset requests are then answered with ERROR_NOT_SERVING.
  // It must outlive the service. Throws ans::Error on bad config or DDS failures.
  DdsService(ServiceConfig config, SimulatorSeam* simulator);
  ~DdsService();  // stops the service thread, deletes the DDS entities
  DdsService(const DdsService&) = delete;
  DdsService& operator=(const DdsService&) = delete;

  void start();
  // A planned shutdown (SIGTERM): refuses joins from now on, tells every joined worker its environments are taken
  // back (a server RELEASE, so it rejoins another server at once instead of waiting for this one's lease to run
  // out), publishes a draining status, and waits up to `timeout` for the workers to acknowledge. Then stop().
  void drain(std::chrono::milliseconds timeout);
  void stop();
  ServiceStats stats() const;  // thread-safe snapshot, refreshed by the service thread after each wake-up
  const std::string& participant_id() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace ans::service
