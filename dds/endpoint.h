#pragma once
// Typed DataWriter / DataReader helpers over a Participant, created from the XML QoS profiles. Heavy (Fast DDS
// headers): include only in the translation units that make endpoints. PubSub is a fastddsgen XPubSubType.
#include <chrono>
#include <functional>
#include <map>
#include <mutex>
#include <string>
#include <thread>

#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>

#include "common/error.h"
#include "common/log.h"
#include "dds/checked_type.h"
#include "dds/participant.h"
#include "dds/wakeup.h"

namespace ans::dds {

// 24 hex digits of the participant GUID prefix behind an instance handle of a remote writer/reader.
std::string participant_of(const eprosima::fastdds::dds::InstanceHandle_t& handle);

// When a sample was written (the writer's clock) and when it reached the reader, in seconds of the system clock
// (std::chrono::system_clock): comparable between processes on one host. See wall_clock_s().
struct SampleTimes {
  double source_s = 0.0;
  double reception_s = 0.0;
};
inline double wall_clock_s() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

enum class DataSharingUse { kParticipant, kProfile };  // see Writer's constructor

enum class PeerEvent { kMatched, kUnmatched, kLivelinessLost };
// Called on a Fast DDS thread: keep it short and thread-safe. `peer` is participant_of(remote endpoint).
using PeerCallback = std::function<void(const std::string& peer, PeerEvent event)>;

namespace detail {
// Polls `count()` until it reaches `n` or the timeout passes (matching is a rare, slow event: polling is fine).
template <typename F>
bool wait_until(F&& done, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!done()) {
    if (std::chrono::steady_clock::now() >= deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return true;
}
}  // namespace detail

template <typename PubSub>
class Writer {
 public:
  using Msg = typename PubSub::type;

  // `wakeup` (optional, must outlive the writer) is notified when a remote reader matches or leaves.
  // `data_sharing`: kParticipant = the profile's data-sharing unless the participant turns it off
  // (TransportConfig::data_sharing); kProfile = the profile's, even then (a UDP-only server that still shares
  // its per-worker observation pools: DdsService).
  Writer(Participant& participant, const std::string& topic, const std::string& profile, Wakeup* wakeup = nullptr,
         DataSharingUse data_sharing = DataSharingUse::kParticipant)
      : participant_(participant), listener_(wakeup) {
    auto* t = participant.topic(topic, new CheckedType<PubSub>());
    eprosima::fastdds::dds::DataWriterQos qos;
    require(participant.publisher()->get_datawriter_qos_from_profile(profile, qos) ==
                eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK,
            "dds: QoS profile " + profile + " is missing from the profiles file");
    if (!participant.config().transport.data_sharing && data_sharing == DataSharingUse::kParticipant) {
      qos.data_sharing().off();
    }
    writer_ = participant.publisher()->create_datawriter(t, qos, &listener_,
                                                         eprosima::fastdds::dds::StatusMask::publication_matched());
    require(writer_ != nullptr, "dds: cannot create writer on topic " + topic + " with QoS profile " + profile);
    participant_.endpoint_created();
  }
  ~Writer() {
    participant_.publisher()->delete_datawriter(writer_);
    participant_.endpoint_deleted();
  }
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  // false when the history is full (KEEP_ALL) or the payload does not fit the bounded type.
  bool write(const Msg& msg) { return writer_->write(const_cast<Msg*>(&msg)); }

  int matched() const {
    eprosima::fastdds::dds::PublicationMatchedStatus status;
    writer_->get_publication_matched_status(status);
    return status.current_count;
  }
  bool wait_for_matched(int n, std::chrono::milliseconds timeout) const {
    return detail::wait_until([&] { return matched() >= n; }, timeout);
  }
  // Whether this writer has matched a reader of participant `peer` (participant_of format). Matching is not
  // symmetric in time: a remote reader can see this writer before this writer knows the reader, and a VOLATILE
  // sample written in between never reaches it. Servers check this before answering a newcomer.
  bool matched_participant(const std::string& peer) const {
    std::lock_guard lock(listener_.mutex);
    return listener_.peers.count(peer) != 0;
  }
  eprosima::fastdds::dds::DataWriter* get() const { return writer_; }

 private:
  struct Listener : eprosima::fastdds::dds::DataWriterListener {
    explicit Listener(Wakeup* w) : wakeup(w) {}
    void on_publication_matched(eprosima::fastdds::dds::DataWriter*,
                                const eprosima::fastdds::dds::PublicationMatchedStatus& s) override {
      {
        std::lock_guard lock(mutex);
        const std::string peer = participant_of(s.last_subscription_handle);
        if (s.current_count_change > 0) {
          ++peers[peer];
        } else if (auto it = peers.find(peer); it != peers.end() && --it->second <= 0) {
          peers.erase(it);
        }
      }
      if (wakeup != nullptr) wakeup->notify();
    }
    Wakeup* wakeup;
    mutable std::mutex mutex;
    std::map<std::string, int> peers;  // remote participant -> matched readers of it
  };

  Participant& participant_;
  Listener listener_;
  eprosima::fastdds::dds::DataWriter* writer_ = nullptr;
};

template <typename PubSub>
class Reader {
 public:
  using Msg = typename PubSub::type;

  // `wakeup` (optional) is notified on every arriving sample; `on_peer` (optional) on remote writers' matching
  // and liveliness changes. Both must outlive the reader.
  // `only_worker` (optional): read only samples addressed to that worker (Participant::topic_for_worker).
  Reader(Participant& participant, const std::string& topic, const std::string& profile, Wakeup* wakeup = nullptr,
         PeerCallback on_peer = {}, const std::string& only_worker = "")
      : participant_(participant), listener_(wakeup != nullptr ? wakeup : &own_wakeup_, std::move(on_peer)) {
    eprosima::fastdds::dds::TopicDescription* t =
        only_worker.empty() ? participant.topic(topic, new CheckedType<PubSub>())
                            : participant.topic_for_worker(topic, new CheckedType<PubSub>(), only_worker);
    using eprosima::fastdds::dds::StatusMask;
    eprosima::fastdds::dds::DataReaderQos qos;
    require(participant.subscriber()->get_datareader_qos_from_profile(profile, qos) ==
                eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK,
            "dds: QoS profile " + profile + " is missing from the profiles file");
    if (!participant.config().transport.data_sharing) qos.data_sharing().off();
    reader_ = participant.subscriber()->create_datareader(
        t, qos, &listener_,
        StatusMask::data_available() << StatusMask::subscription_matched() << StatusMask::liveliness_changed());
    require(reader_ != nullptr, "dds: cannot create reader on topic " + topic + " with QoS profile " + profile);
    participant_.endpoint_created();
  }
  ~Reader() {
    participant_.subscriber()->delete_datareader(reader_);
    participant_.endpoint_deleted();
  }
  Reader(const Reader&) = delete;
  Reader& operator=(const Reader&) = delete;

  // Takes the next valid sample; `sender` gets the writer's participant (participant_of). false when empty.
  bool take(Msg& out, std::string* sender = nullptr) { return take(out, sender, nullptr); }
  // Same, and `times` gets when the writer wrote the sample and when it reached this reader (stage timing).
  bool take(Msg& out, std::string* sender, SampleTimes* times) {
    eprosima::fastdds::dds::SampleInfo info;
    while (reader_->take_next_sample(&out, &info) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;  // instance state changes (disposed / no writers)
      if (sender != nullptr) *sender = participant_of(info.publication_handle);
      if (times != nullptr) {
        times->source_s = info.source_timestamp.to_ns() * 1e-9;
        times->reception_s = info.reception_timestamp.to_ns() * 1e-9;
      }
      return true;
    }
    return false;
  }

  // Waits up to `timeout` for a sample and takes it.
  bool take_wait(Msg& out, std::chrono::microseconds timeout, std::string* sender = nullptr) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    std::uint64_t seen = listener_.wakeup->count();
    for (;;) {
      if (take(out, sender)) return true;
      const auto now = std::chrono::steady_clock::now();
      if (now >= deadline) return false;
      seen = listener_.wakeup->wait_for(seen, std::chrono::duration_cast<std::chrono::microseconds>(deadline - now));
    }
  }

  int matched() const {
    eprosima::fastdds::dds::SubscriptionMatchedStatus status;
    reader_->get_subscription_matched_status(status);
    return status.current_count;
  }
  bool wait_for_matched(int n, std::chrono::milliseconds timeout) const {
    return detail::wait_until([&] { return matched() >= n; }, timeout);
  }
  eprosima::fastdds::dds::DataReader* get() const { return reader_; }

 private:
  struct Listener : eprosima::fastdds::dds::DataReaderListener {
    Listener(Wakeup* w, PeerCallback cb) : wakeup(w), on_peer(std::move(cb)) {}
    void on_data_available(eprosima::fastdds::dds::DataReader*) override { wakeup->notify(); }
    void on_subscription_matched(eprosima::fastdds::dds::DataReader*,
                                 const eprosima::fastdds::dds::SubscriptionMatchedStatus& s) override {
      if (on_peer) {
        on_peer(participant_of(s.last_publication_handle),
                s.current_count_change > 0 ? PeerEvent::kMatched : PeerEvent::kUnmatched);
      }
      wakeup->notify();
    }
    void on_liveliness_changed(eprosima::fastdds::dds::DataReader*,
                               const eprosima::fastdds::dds::LivelinessChangedStatus& s) override {
      if (on_peer && s.not_alive_count_change > 0) {
        on_peer(participant_of(s.last_publication_handle), PeerEvent::kLivelinessLost);
      }
      wakeup->notify();
    }
    Wakeup* wakeup;
    PeerCallback on_peer;
  };

  Participant& participant_;
  Wakeup own_wakeup_;
  Listener listener_;
  eprosima::fastdds::dds::DataReader* reader_ = nullptr;
};

}  // namespace ans::dds
