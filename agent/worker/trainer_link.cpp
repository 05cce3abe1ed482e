#include "agent/worker/trainer_link.h"

#include <condition_variable>
#include <mutex>
#include <thread>

#include "agent/worker/trainer_wire.h"
#include "dds/endpoint.h"
#include "dds/topics.h"
#include "idl/rolloutPubSubTypes.h"
#include "idl/weightsPubSubTypes.h"

namespace ans::worker {
namespace {

dds::DdsConfig link_config(dds::DdsConfig c) {
  c.transport.shm = false;  // UDP only: see the header
  c.transport.data_sharing = false;
  if (c.security.enabled() && c.security.identity.empty()) c.security.identity = "worker";
  if (c.participant_name.empty()) c.participant_name = "ans-trainer-link";
  c.validate();
  return c;
}

}  // namespace

struct TrainerLink::Impl {
  explicit Impl(const dds::DdsConfig& config)
      : participant(link_config(config)),
        steps(participant, wire::kStepsTopic, wire::kRolloutWriter),
        globals(participant, wire::kGlobalsTopic, wire::kRolloutWriter),
        episodes(participant, wire::kEpisodesTopic, wire::kRolloutWriter),
        weights(participant, dds::topics::kWeights, dds::profiles::kWeightsReader, &wakeup) {
    receiver = std::thread([this] { receive(); });
  }
  ~Impl() {
    {
      std::lock_guard lock(callback_mutex);
      stopping = true;
    }
    callback_cv.notify_all();
    wakeup.notify();
    receiver.join();
  }

  void receive() {
    msg::WeightsChunk chunk;
    std::uint64_t seen = wakeup.count();
    for (;;) {
      WeightsCallback cb;
      {
        std::unique_lock lock(callback_mutex);
        // Chunks stay in the reader's (transient-local) history until a callback exists.
        callback_cv.wait(lock, [&] { return stopping || callback != nullptr; });
        if (stopping) return;
        cb = callback;
      }
      while (weights.take(chunk)) {
        std::string note;
        std::optional<wire::WeightsBlob> blob = assembler.add(chunk, &note);
        if (!note.empty()) {
          log::warn("trainer-link", note);
          std::lock_guard lock(stats_mutex);
          ++stats.weights_rejected;
        }
        if (blob) {
          {
            std::lock_guard lock(stats_mutex);
            ++stats.weights_received;
          }
          cb(blob->model, blob->version, std::move(blob->bytes));
        }
      }
      seen = wakeup.wait_for(seen, std::chrono::milliseconds(200));
      std::lock_guard lock(callback_mutex);
      if (stopping) return;
    }
  }

  dds::Participant participant;
  dds::Wakeup wakeup;
  dds::Writer<msg::StepSamplesPubSubType> steps;
  dds::Writer<msg::GlobalSampleMsgPubSubType> globals;
  dds::Writer<msg::EpisodeSummaryMsgPubSubType> episodes;
  dds::Reader<msg::WeightsChunkPubSubType> weights;
  wire::WeightsAssembler assembler;  // receiver thread only

  std::mutex write_mutex;  // the messages below and the sequence numbers
  msg::StepSamples step_msg;
  msg::GlobalSampleMsg global_msg;
  msg::EpisodeSummaryMsg episode_msg;
  std::uint64_t step_seq = 0, global_seq = 0;
  bool oversize_logged = false;

  std::mutex callback_mutex;
  std::condition_variable callback_cv;
  WeightsCallback callback;
  bool stopping = false;

  mutable std::mutex stats_mutex;
  TrainerLinkStats stats;
  std::thread receiver;
};

TrainerLink::TrainerLink(const dds::DdsConfig& config) : impl_(std::make_unique<Impl>(config)) {}
TrainerLink::~TrainerLink() = default;

bool TrainerLink::publish_steps(std::span<const learned::StepSample> samples) {
  if (samples.empty() || !trainer_present()) return true;
  std::lock_guard lock(impl_->write_mutex);
  bool all = true;
  for (std::size_t begin = 0; begin < samples.size(); begin += msg::kMaxRolloutSteps) {
    const std::size_t n = std::min<std::size_t>(msg::kMaxRolloutSteps, samples.size() - begin);
    auto& m = impl_->step_msg;
    m.samples().resize(n);
    try {
      for (std::size_t i = 0; i < n; ++i) wire::to_msg(samples[begin + i], m.samples()[i]);
    } catch (const Error& e) {
      if (!impl_->oversize_logged) log::error("trainer-link", e.what(), " (samples not sent)");
      impl_->oversize_logged = true;
      all = false;
      std::lock_guard s(impl_->stats_mutex);
      impl_->stats.steps_dropped += n;
      continue;
    }
    m.seq(++impl_->step_seq);
    const bool ok = impl_->steps.write(m);
    std::lock_guard s(impl_->stats_mutex);
    ++impl_->stats.step_messages;
    (ok ? impl_->stats.steps_sent : impl_->stats.steps_dropped) += n;
    all = all && ok;
  }
  return all;
}

bool TrainerLink::publish_globals(std::span<const learned::GlobalSample> samples) {
  if (samples.empty() || !trainer_present()) return true;
  std::lock_guard lock(impl_->write_mutex);
  bool all = true;
  for (const learned::GlobalSample& g : samples) {
    bool ok = false;
    try {
      wire::to_msg(g, impl_->global_msg);
      impl_->global_msg.seq(++impl_->global_seq);
      ok = impl_->globals.write(impl_->global_msg);
    } catch (const Error& e) {
      if (!impl_->oversize_logged) log::error("trainer-link", e.what(), " (sample not sent)");
      impl_->oversize_logged = true;
    }
    std::lock_guard s(impl_->stats_mutex);
    ++(ok ? impl_->stats.globals_sent : impl_->stats.globals_dropped);
    all = all && ok;
  }
  return all;
}

bool TrainerLink::publish_episode(const learned::EpisodeSummary& summary) {
  if (!trainer_present()) return true;
  std::lock_guard lock(impl_->write_mutex);
  wire::to_msg(summary, impl_->episode_msg);
  const bool ok = impl_->episodes.write(impl_->episode_msg);
  std::lock_guard s(impl_->stats_mutex);
  ++(ok ? impl_->stats.episodes_sent : impl_->stats.episodes_dropped);
  return ok;
}

void TrainerLink::on_weights(WeightsCallback callback) {
  {
    std::lock_guard lock(impl_->callback_mutex);
    impl_->callback = std::move(callback);
  }
  impl_->callback_cv.notify_all();
}

bool TrainerLink::trainer_present() const { return impl_->steps.matched() > 0; }

TrainerLinkStats TrainerLink::stats() const {
  std::lock_guard lock(impl_->stats_mutex);
  return impl_->stats;
}

const std::string& TrainerLink::id() const { return impl_->participant.guid_prefix(); }

}  // namespace ans::worker
