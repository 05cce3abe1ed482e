#include "server/service/worker_client.h"

#include "common/error.h"
#include "common/log.h"
#include "dds/endpoint.h"
#include "dds/participant.h"
#include "dds/topics.h"
#include "idl/controlPubSubTypes.h"
#include "idl/stepPubSubTypes.h"

namespace ans::service {
namespace {
// await()'s timeout, told apart from a rejection so join() can send its request again.
struct NoAnswer : Error {
  using Error::Error;
};
}  // namespace
namespace {
using Clock = std::chrono::steady_clock;
}

struct WorkerClient::Impl {
  explicit Impl(const dds::DdsConfig& config)
      : participant(config),
        requests(participant, dds::topics::kStepRequest, dds::profiles::kRequestWriter),
        controls(participant, dds::topics::kControl, dds::profiles::kControlWriter),
        // This worker's own observation topic: no other worker's batch is ever sent here.
        observations(participant, dds::topics::observation_for(participant.guid_prefix()),
                     dds::profiles::kObservationReader, &wakeup),
        assignments(participant, dds::topics::kAssignment, dds::profiles::kControlReader, &wakeup, {},
                    participant.guid_prefix()),
        errors(participant, dds::topics::kError, dds::profiles::kErrorReader, &wakeup, {}, participant.guid_prefix()),
        status(participant, dds::topics::kStatus, dds::profiles::kStatusReader) {}

  // Waits for the answer to `rid`: an observation batch (into out), an assignment (into assignment) or an error.
  // Returns the rejection for errors; throws ans::Error on timeout.
  std::optional<Rejection> await(std::uint64_t rid, msg::ObservationBatch* out, msg::EpisodeControl* assignment,
                                 std::chrono::milliseconds timeout) {
    const auto deadline = Clock::now() + timeout;
    const std::string& me = participant.guid_prefix();
    std::uint64_t seen = wakeup.count();
    msg::ErrorReply err;
    for (;;) {
      while (errors.take(err)) {
        if (err.worker() == me && err.request_id() == rid) {
          return Rejection{static_cast<RejectCode>(err.code()), err.reason().to_string()};
        }
      }
      if (out != nullptr) {
        dds::SampleTimes times;
        while (observations.take(*out, nullptr, &times)) {
          if (out->worker() == me && out->request_id() == rid) {
            timing.batch_source_s = times.source_s;
            timing.batch_received_s = times.reception_s;
            timing.batch_taken_s = dds::wall_clock_s();
            return std::nullopt;
          }
        }
      }
      if (assignment != nullptr) {
        while (assignments.take(*assignment)) {
          if (assignment->worker() == me && assignment->request_id() == rid) return std::nullopt;
        }
      }
      const auto now = Clock::now();
      if (now >= deadline) {
        throw NoAnswer("worker " + me + ": no answer from the server to request " + std::to_string(rid) + " within " +
                       std::to_string(timeout.count()) + " ms");
      }
      seen = wakeup.wait_for(seen, std::chrono::duration_cast<std::chrono::microseconds>(deadline - now));
    }
  }

  dds::Participant participant;
  dds::Wakeup wakeup;
  dds::Writer<msg::StepRequestPubSubType> requests;
  dds::Writer<msg::EpisodeControlPubSubType> controls;
  dds::Reader<msg::ObservationBatchPubSubType> observations;
  dds::Reader<msg::EpisodeControlPubSubType> assignments;
  dds::Reader<msg::ErrorReplyPubSubType> errors;
  dds::Reader<msg::ServerStatusPubSubType> status;
  StepTiming timing;
};

WorkerClient::WorkerClient(const dds::DdsConfig& config) : impl_(std::make_unique<Impl>(config)) {}

WorkerClient::~WorkerClient() {
  if (joined_) {
    try {
      goodbye();
    } catch (const std::exception& e) {
      log::warn("worker", "goodbye failed: ", e.what());
    }
  }
}

const WorkerId& WorkerClient::id() const { return impl_->participant.guid_prefix(); }

bool WorkerClient::wait_for_server(std::chrono::milliseconds timeout) {
  const auto deadline = Clock::now() + timeout;
  auto left = [&] {
    return std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
  };
  // Not the observation reader: the server makes this worker's observation writer when it joins (join()).
  return impl_->requests.wait_for_matched(1, left()) && impl_->controls.wait_for_matched(1, left()) &&
         impl_->assignments.wait_for_matched(1, left()) && impl_->errors.wait_for_matched(1, left());
}

std::vector<EnvId> WorkerClient::join(std::size_t count, std::chrono::milliseconds timeout) {
  return send_join(next_request_id(), count, timeout);
}

std::vector<EnvId> WorkerClient::send_join(std::uint64_t request_id, std::size_t count,
                                           std::chrono::milliseconds timeout) {
  msg::EpisodeControl c;
  c.worker(id());
  c.request_id(request_id);
  c.kind(msg::CONTROL_JOIN);
  c.count(static_cast<std::uint32_t>(count));
  msg::EpisodeControl assignment;
  // Matching is not symmetric in time: our writer may know the server's control reader before that reader knows
  // our writer, and a VOLATILE reader drops what came before. So the JOIN is sent again (same request id: the
  // server answers a repeat with the same assignment) after 250 ms, 500 ms, 1 s, ... until the timeout.
  const auto deadline = Clock::now() + timeout;
  for (std::chrono::milliseconds wait{250};; wait *= 2) {
    require(impl_->controls.write(c), "worker " + id() + ": could not send the join request");
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
    try {
      if (auto rej = impl_->await(c.request_id(), nullptr, &assignment, std::min(wait, std::max(left, std::chrono::milliseconds(1))))) {
        throw Error("worker " + id() + ": join refused: " + rej->reason);
      }
      break;
    } catch (const NoAnswer&) {
      if (Clock::now() >= deadline) {
        throw Error("worker " + id() + ": no answer from the server to the join request " +
                    std::to_string(c.request_id()) + " within " + std::to_string(timeout.count()) + " ms");
      }
      log::info("worker", id(), ": no answer to join request ", c.request_id(), " after ", wait.count(),
                " ms; sending it again");
    }
  }
  joined_ = true;
  // The server answered once its observation writer for us matched our reader; our side matches it about then.
  // A batch that comes before is repaired by RELIABLE, so this wait only avoids that delay.
  impl_->observations.wait_for_matched(1, std::min<std::chrono::milliseconds>(timeout, std::chrono::seconds(2)));
  return {assignment.env_ids().begin(), assignment.env_ids().end()};
}

std::optional<Rejection> WorkerClient::reset(std::span<const EnvId> envs, const std::string& scene,
                                             std::uint64_t episode_id, msg::ObservationBatch& out,
                                             std::chrono::milliseconds timeout) {
  msg::EpisodeControl c;
  c.worker(id());
  c.request_id(next_request_id());
  c.kind(msg::CONTROL_RESET);
  c.env_ids(std::vector<std::uint32_t>(envs.begin(), envs.end()));
  c.scene(scene);
  c.episode_id(episode_id);
  require(impl_->controls.write(c), "worker " + id() + ": could not send the reset request");
  return impl_->await(c.request_id(), &out, nullptr, timeout);
}

std::optional<Rejection> WorkerClient::step(std::span<const EnvId> envs, std::span<const std::uint8_t> actions,
                                            msg::ObservationBatch& out, std::chrono::milliseconds timeout,
                                            bool want_supervision) {
  msg::StepRequest r;
  r.worker(id());
  r.request_id(next_request_id());
  r.seq(++last_seq_);
  r.env_ids(std::vector<std::uint32_t>(envs.begin(), envs.end()));
  r.actions(std::vector<std::uint8_t>(actions.begin(), actions.end()));
  r.want_supervision(want_supervision);
  return send_step(r, out, timeout);
}

std::optional<Rejection> WorkerClient::send_step(const msg::StepRequest& request, msg::ObservationBatch& out,
                                                 std::chrono::milliseconds timeout) {
  impl_->timing = StepTiming{};
  impl_->timing.request_write_s = dds::wall_clock_s();
  require(impl_->requests.write(request),
          "worker " + id() + ": step request " + std::to_string(request.request_id()) + " could not be sent");
  impl_->timing.request_sent_s = dds::wall_clock_s();
  return impl_->await(request.request_id(), &out, nullptr, timeout);
}

const StepTiming& WorkerClient::last_step_timing() const { return impl_->timing; }

std::optional<ServerInfo> WorkerClient::status(std::chrono::milliseconds timeout) {
  msg::ServerStatus st;
  bool got = false;
  while (impl_->status.take(st)) got = true;  // the latest one
  if (!got && !impl_->status.take_wait(st, std::chrono::duration_cast<std::chrono::microseconds>(timeout))) {
    return std::nullopt;
  }
  ServerInfo info;
  info.name = st.server().to_string();
  info.envs_total = st.envs_total();
  info.envs_free = st.envs_free();
  info.envs_assigned = st.envs_assigned();
  info.workers = st.workers();
  for (const auto& s : st.scenes()) info.scenes.push_back(s.to_string());
  info.load = st.load();
  info.steps_total = st.steps_total();
  return info;
}

void WorkerClient::release(std::span<const EnvId> envs) {
  msg::EpisodeControl c;
  c.worker(id());
  c.request_id(next_request_id());
  c.kind(msg::CONTROL_RELEASE);
  c.env_ids(std::vector<std::uint32_t>(envs.begin(), envs.end()));
  require(impl_->controls.write(c), "worker " + id() + ": could not send the release request");
}

void WorkerClient::goodbye() {
  msg::EpisodeControl c;
  c.worker(id());
  c.request_id(next_request_id());
  c.kind(msg::CONTROL_GOODBYE);
  joined_ = false;
  require(impl_->controls.write(c), "worker " + id() + ": could not send goodbye");
  // Give the reliable writer a moment to deliver it before the participant goes away.
  impl_->controls.get()->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(0, 500'000'000));
}

}  // namespace ans::service
