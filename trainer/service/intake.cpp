#include "trainer/service/intake.h"

#include <condition_variable>
#include <deque>
#include <map>
#include <mutex>
#include <thread>

#include "agent/worker/trainer_wire.h"
#include "common/error.h"
#include "common/log.h"
#include "dds/endpoint.h"
#include "idl/rolloutPubSubTypes.h"

namespace ans::trainer {

namespace wire = worker::wire;

void IntakeConfig::validate() const {
  require(max_steps >= 1 && max_globals >= 1 && max_episodes >= 1, "trainer intake: queue limits must be >= 1");
}

struct SampleIntake::Impl {
  Impl(dds::Participant& p, const IntakeConfig& c)
      : cfg((c.validate(), c)),
        steps_reader(p, wire::kStepsTopic, wire::kRolloutReader, &wakeup),
        globals_reader(p, wire::kGlobalsTopic, wire::kRolloutReader, &wakeup),
        episodes_reader(p, wire::kEpisodesTopic, wire::kRolloutReader, &wakeup),
        thread([this] { run(); }) {}
  ~Impl() {
    stopping = true;
    wakeup.notify();
    thread.join();
  }

  // One log line per second at most, with the count of rejections in between.
  void reject(const std::string& worker, const std::string& what, const std::string& why) {
    std::lock_guard lock(mutex);
    ++stats.rejected;
    stats.last_reject = what + " from " + worker + ": " + why;
    const auto now = std::chrono::steady_clock::now();
    if (now - last_log >= std::chrono::seconds(1)) {
      log::warn("trainer", "rejected ", stats.last_reject, " (", stats.rejected, " rejected so far)");
      last_log = now;
    }
  }

  void track_seq(std::map<std::string, std::uint64_t>& last, const std::string& worker, std::uint64_t seq) {
    auto [it, fresh] = last.try_emplace(worker, seq);
    if (!fresh) {
      if (seq > it->second + 1) stats.lost_messages += seq - it->second - 1;
      it->second = seq;
    }
    stats.workers = std::max(stats.workers, std::max(last_steps.size(), last_globals.size()));
  }

  void run() {
    msg::StepSamples sm;
    msg::GlobalSampleMsg gm;
    msg::EpisodeSummaryMsg em;
    std::string who;
    std::uint64_t seen = wakeup.count();
    while (!stopping) {
      bool any = false;
      while (steps_reader.take(sm, &who)) {
        any = true;
        std::vector<learned::StepSample> ok;
        ok.reserve(sm.samples().size());
        std::size_t bytes = 0;
        for (const auto& m : sm.samples()) {
          learned::StepSample s;
          bytes += wire::payload_bytes(m);
          if (auto why = wire::from_msg(m, s)) {
            reject(who, "step sample", *why);
          } else {
            ok.push_back(std::move(s));
          }
        }
        std::lock_guard lock(mutex);
        ++stats.step_messages;
        stats.bytes += bytes;
        track_seq(last_steps, who, sm.seq());
        for (auto& s : ok) {
          ++stats.steps;
          if (steps.size() >= cfg.max_steps) {
            ++stats.queue_dropped;
          } else {
            steps.push_back({who, std::move(s)});
          }
        }
      }
      while (globals_reader.take(gm, &who)) {
        any = true;
        learned::GlobalSample g;
        if (auto why = wire::from_msg(gm, g)) {
          reject(who, "global sample", *why);
          continue;
        }
        std::lock_guard lock(mutex);
        ++stats.globals;
        stats.bytes += wire::payload_bytes(gm);
        track_seq(last_globals, who, gm.seq());
        if (globals.size() >= cfg.max_globals) {
          ++stats.queue_dropped;
        } else {
          globals.push_back({who, std::move(g)});
        }
      }
      while (episodes_reader.take(em, &who)) {
        any = true;
        learned::EpisodeSummary e;
        if (auto why = wire::from_msg(em, e)) {
          reject(who, "episode summary", *why);
          continue;
        }
        std::lock_guard lock(mutex);
        ++stats.episodes;
        if (episodes.size() >= cfg.max_episodes) {
          ++stats.queue_dropped;
        } else {
          episodes.push_back({who, e});
        }
      }
      if (any) queued_cv.notify_all();
      seen = wakeup.wait_for(seen, std::chrono::milliseconds(100));
    }
  }

  IntakeConfig cfg;
  dds::Wakeup wakeup;
  dds::Reader<msg::StepSamplesPubSubType> steps_reader;
  dds::Reader<msg::GlobalSampleMsgPubSubType> globals_reader;
  dds::Reader<msg::EpisodeSummaryMsgPubSubType> episodes_reader;

  mutable std::mutex mutex;
  std::condition_variable queued_cv;
  std::deque<FromWorker<learned::StepSample>> steps;
  std::deque<FromWorker<learned::GlobalSample>> globals;
  std::deque<FromWorker<learned::EpisodeSummary>> episodes;
  IntakeStats stats;
  std::map<std::string, std::uint64_t> last_steps, last_globals;
  std::chrono::steady_clock::time_point last_log{};
  std::atomic<bool> stopping{false};
  std::thread thread;  // last: starts after everything above exists
};

SampleIntake::SampleIntake(dds::Participant& participant, const IntakeConfig& config)
    : impl_(std::make_unique<Impl>(participant, config)) {}
SampleIntake::~SampleIntake() = default;

std::size_t SampleIntake::drain(std::vector<FromWorker<learned::StepSample>>& steps,
                                std::vector<FromWorker<learned::GlobalSample>>& globals,
                                std::vector<FromWorker<learned::EpisodeSummary>>& episodes) {
  std::lock_guard lock(impl_->mutex);
  const std::size_t n = impl_->steps.size() + impl_->globals.size() + impl_->episodes.size();
  for (auto& s : impl_->steps) steps.push_back(std::move(s));
  for (auto& g : impl_->globals) globals.push_back(std::move(g));
  for (auto& e : impl_->episodes) episodes.push_back(std::move(e));
  impl_->steps.clear(), impl_->globals.clear(), impl_->episodes.clear();
  return n;
}

void SampleIntake::wait(std::chrono::milliseconds timeout) {
  std::unique_lock lock(impl_->mutex);
  impl_->queued_cv.wait_for(lock, timeout, [&] {
    return !impl_->steps.empty() || !impl_->globals.empty() || !impl_->episodes.empty();
  });
}

IntakeStats SampleIntake::stats() const {
  std::lock_guard lock(impl_->mutex);
  return impl_->stats;
}

int SampleIntake::matched_workers() const { return impl_->steps_reader.matched(); }

}  // namespace ans::trainer
