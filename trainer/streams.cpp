#include "trainer/streams.h"

#include <algorithm>

#include "common/error.h"

namespace ans::trainer {

std::vector<std::uint8_t> crop_projection_bits(const std::vector<std::uint8_t>& bits, int Vs, int V) {
  require(V > 0 && V <= Vs && (Vs - V) % 2 == 0, "crop_projection_bits: cannot crop " + std::to_string(Vs) + " to " +
                                                      std::to_string(V));
  require(bits.size() * 8 == 2 * static_cast<std::size_t>(Vs) * Vs, "crop_projection_bits: wrong input size");
  std::vector<std::uint8_t> out((2 * static_cast<std::size_t>(V) * V + 7) / 8, 0);
  const int row0 = Vs - V, col0 = (Vs - V) / 2;
  std::size_t o = 0;
  for (int c = 0; c < 2; ++c)
    for (int i = 0; i < V; ++i)
      for (int j = 0; j < V; ++j, ++o) {
        const std::size_t k = (static_cast<std::size_t>(c) * Vs + row0 + i) * Vs + col0 + j;
        if ((bits[k >> 3] >> (k & 7)) & 1) out[o >> 3] |= static_cast<std::uint8_t>(1u << (o & 7));
      }
  return out;
}


StepStreams::StepStreams(int sequence_length, std::size_t max_queued_sequences, std::size_t max_streams)
    : T_(sequence_length), max_queued_(max_queued_sequences), max_streams_(max_streams) {
  require(T_ >= 1 && max_queued_ >= 1 && max_streams_ >= 1, "step streams: T, queue and stream limits must be >= 1");
}

void StepStreams::evict_if_needed() {
  if (streams_.size() < max_streams_) return;
  // A worker that left keeps its slots until newer streams need the room: drop the least recently touched.
  auto oldest = std::min_element(streams_.begin(), streams_.end(),
                                 [](const auto& a, const auto& b) { return a.second.touched < b.second.touched; });
  streams_.erase(oldest);
}

void StepStreams::add(const std::string& worker, learned::StepSample s, const PairFn& on_pair) {
  ++stats_.steps;
  StreamKey key{worker, s.env};
  auto it = streams_.find(key);
  if (it == streams_.end()) {
    evict_if_needed();
    it = streams_.emplace(key, Stream{}).first;
  }
  Stream& st = it->second;
  st.touched = ++clock_;
  const bool consecutive = st.has_last && st.last.episode == s.episode && s.step == st.last.step + 1;
  if (st.has_last && st.last.episode == s.episode && !consecutive) ++stats_.pair_breaks;
  if (consecutive && s.has_supervision) {
    on_pair(st.last, s);
    ++stats_.pairs;
  }
  // Imitation run: consecutive steps with a target; anything else restarts it (GRU state from zeros).
  if (!consecutive || s.expert_action < 0) {
    st.run.clear();
    st.run_reset = true;
  }
  if (s.expert_action >= 0) {
    st.run.push_back(s);
    if (static_cast<int>(st.run.size()) == T_) {
      ++stats_.sequences;
      if (total_queued_ >= max_queued_) {
        // The trainer is behind on the local policy: this sequence is lost and the stream's chain breaks.
        ++stats_.sequences_dropped;
        st.run_reset = true;
      } else {
        queued_[key].push_back(LocalSequence{key, st.run_reset, std::move(st.run)});
        ++total_queued_;
        st.run_reset = false;
      }
      st.run.clear();
    }
  }
  st.last = std::move(s);
  st.has_last = true;
}

bool StepStreams::backlog() const {
  return std::any_of(queued_.begin(), queued_.end(), [](const auto& q) { return q.second.size() >= 2; });
}

std::vector<LocalSequence> StepStreams::take(std::size_t max) {
  // Oldest first: order streams by the age of their front sequence is not tracked; map order is deterministic.
  std::vector<LocalSequence> out;
  for (auto it = queued_.begin(); it != queued_.end() && out.size() < max;) {
    out.push_back(std::move(it->second.front()));
    it->second.pop_front();
    --total_queued_;
    it = it->second.empty() ? queued_.erase(it) : std::next(it);
  }
  return out;
}

GlobalColumns::GlobalColumns(int steps, std::size_t max_streams) : T_(steps), max_streams_(max_streams) {
  require(T_ >= 1 && max_streams_ >= 1, "global columns: steps and stream limit must be >= 1");
}

std::optional<PpoColumn> GlobalColumns::add(const std::string& worker, learned::GlobalSample g) {
  ++stats_.decisions;
  StreamKey key{worker, g.env};
  auto it = partial_.find(key);
  if (it == partial_.end()) {
    if (partial_.size() >= max_streams_) {
      partial_.erase(std::min_element(partial_.begin(), partial_.end(), [](const auto& a, const auto& b) {
        return a.second.touched < b.second.touched;
      }));
    }
    it = partial_.emplace(key, Partial{}).first;
  }
  Partial& p = it->second;
  p.touched = ++clock_;
  if (!p.samples.empty()) {
    const learned::GlobalSample& last = p.samples.back();
    const bool follows = last.done ? g.decision == 0 && g.episode != last.episode
                                   : g.episode == last.episode && g.decision == last.decision + 1;
    if (!follows) {
      ++stats_.breaks;  // a lost decision: the returns of the partial column would be wrong
      p.samples.clear();
    }
  }
  p.samples.push_back(std::move(g));
  const bool ended = p.samples.back().done;
  const auto n = static_cast<int>(p.samples.size());
  if (n < T_ || (n == T_ && !ended)) return std::nullopt;  // (n == T_ without done: wait for the bootstrap state)
  PpoColumn c;
  c.key = key;
  if (n == T_) {  // ended an episode: no bootstrap needed (masked)
    c.steps = std::move(p.samples);
    p.samples.clear();
  } else {
    c.bootstrap = p.samples.back();
    p.samples.pop_back();
    c.steps = std::move(p.samples);
    p.samples.assign(1, *c.bootstrap);  // the state after this column starts the next one
  }
  c.min_version = c.steps.front().weights_version;
  for (const auto& s : c.steps) c.min_version = std::min(c.min_version, s.weights_version);
  ++stats_.columns;
  return c;
}

}  // namespace ans::trainer
