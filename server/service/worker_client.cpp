#include "server/service/worker_client.h"

#include "server/service/worker_client_impl.h"

namespace ans::service {
using Clock = std::chrono::steady_clock;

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

std::vector<ServerInfo> WorkerClient::servers() { return impl_->alive_servers(); }

std::vector<EnvId> WorkerClient::send_join(std::uint64_t request_id, std::size_t count,
                                           std::chrono::milliseconds timeout, std::size_t min_count) {
  msg::EpisodeControl c;
  c.worker(id());
  c.request_id(request_id);
  c.kind(msg::CONTROL_JOIN);
  c.count(static_cast<std::uint32_t>(count));
  c.min_count(static_cast<std::uint32_t>(min_count));
  c.server(server_);
  msg::EpisodeControl assignment;
  // Matching is not symmetric in time: our writer may know the server's control reader before that reader knows
  // our writer, and a VOLATILE reader drops what came before. So the JOIN is sent again (same request id: the
  // server answers a repeat with the same assignment) after 250 ms, 500 ms, 1 s, ... until the timeout.
  const auto deadline = Clock::now() + timeout;
  for (std::chrono::milliseconds wait{250};; wait *= 2) {
    require(impl_->controls.write(c), "worker " + id() + ": could not send the join request");
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
    try {
      if (auto rej = impl_->await(c.request_id(), server_, false, nullptr, &assignment,
                                  std::min(wait, std::max(left, std::chrono::milliseconds(1))))) {
        throw Refused("worker " + id() + ": join refused: " + rej->reason, rej->reason);
      }
      break;
    } catch (const NoAnswer&) {
      if (Clock::now() >= deadline) {
        throw NoAnswer("worker " + id() + ": no answer from " + (server_.empty() ? "the server" : server_) +
                       " to the join request " + std::to_string(c.request_id()) + " within " +
                       std::to_string(timeout.count()) + " ms");
      }
      log::info("worker", id(), ": no answer to join request ", c.request_id(), " after ", wait.count(),
                " ms; sending it again");
    }
  }
  if (server_.empty()) server_ = assignment.server().to_string();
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
  c.server(server_);
  require(impl_->controls.write(c), "worker " + id() + ": could not send the reset request");
  return impl_->await(c.request_id(), server_, joined_, &out, nullptr, timeout);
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
  r.server(server_);
  return send_step(r, out, timeout);
}

std::optional<Rejection> WorkerClient::send_step(const msg::StepRequest& request, msg::ObservationBatch& out,
                                                 std::chrono::milliseconds timeout) {
  impl_->timing = StepTiming{};
  impl_->timing.request_write_s = dds::wall_clock_s();
  require(impl_->requests.write(request),
          "worker " + id() + ": step request " + std::to_string(request.request_id()) + " could not be sent");
  impl_->timing.request_sent_s = dds::wall_clock_s();
  return impl_->await(request.request_id(), server_, joined_, &out, nullptr, timeout);
}

const StepTiming& WorkerClient::last_step_timing() const { return impl_->timing; }

std::optional<ServerInfo> WorkerClient::status(std::chrono::milliseconds timeout) {
  const auto deadline = Clock::now() + timeout;
  std::uint64_t seen = impl_->wakeup.count();
  for (;;) {
    const std::vector<ServerInfo> alive = impl_->alive_servers();
    const ServerInfo* best = nullptr;
    for (const ServerInfo& s : alive) {
      if (!server_.empty()) {
        if (s.name == server_) best = &s;
      } else if (choice_.suits(s) && (best == nullptr || s.envs_free > best->envs_free)) {
        best = &s;
      }
    }
    if (best != nullptr) return *best;
    if (Clock::now() >= deadline) return std::nullopt;
    seen = impl_->wakeup.wait_for(seen, std::chrono::milliseconds(50));
  }
}

void WorkerClient::release(std::span<const EnvId> envs) {
  msg::EpisodeControl c;
  c.worker(id());
  c.request_id(next_request_id());
  c.kind(msg::CONTROL_RELEASE);
  c.env_ids(std::vector<std::uint32_t>(envs.begin(), envs.end()));
  c.server(server_);
  require(impl_->controls.write(c), "worker " + id() + ": could not send the release request");
}

void WorkerClient::goodbye() {
  msg::EpisodeControl c;
  c.worker(id());
  c.request_id(next_request_id());
  c.kind(msg::CONTROL_GOODBYE);
  c.server(server_);
  joined_ = false;
  require(impl_->controls.write(c), "worker " + id() + ": could not send goodbye");
  // Give the reliable writer a moment to deliver it before the participant goes away (not a lost server's).
  if (!impl_->lost.load())
    impl_->controls.get()->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(0, 500'000'000));
}

}  // namespace ans::service
