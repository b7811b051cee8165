#include "learner/actor_table.hpp"

#include <fmt/format.h>

namespace buckrl::learner {

ActorInfo* ActorTable::find_or_add(std::int32_t id) {
  if (auto it = actors_.find(id); it != actors_.end()) return &it->second;
  if (id >= 0 && actors_.size() < max_actors_) return &actors_[id];
  ++refused_;
  return nullptr;
}

SequenceVerdict ActorTable::on_batch(ActorInfo& a, std::uint64_t incarnation, std::uint64_t seq,
                                     std::uint64_t weights_version, std::uint64_t participant) {
  SequenceVerdict v;
  if (a.participant != 0 && participant != a.participant) {
    v.why = fmt::format("written by participant {:x}, not {:x} that announced the actor",
                        participant, a.participant);
    ++a.foreign;
    ++foreign_;
    on_refused(a);
    return v;
  }
  if (incarnation != a.incarnation) {
    v.restarted = a.incarnation != 0;
    a.incarnation = incarnation;
    a.next_seq = seq;
    a.dropped = 0;
  }
  if (seq < a.next_seq || seq - a.next_seq > kMaxGap) {
    v.why = fmt::format("sequence {} after {}", seq, a.next_seq);
    on_refused(a);
    return v;
  }
  v.accepted = true;
  v.dropped = seq - a.next_seq;
  a.dropped += v.dropped;
  dropped_ += v.dropped;
  a.next_seq = seq + 1;
  a.acting_version = weights_version;
  ++a.batches;
  return v;
}

void ActorTable::on_refused(ActorInfo& a) {
  ++a.rejected;
  ++refused_;
}

bool ActorTable::on_stats(ActorInfo& a, std::uint64_t incarnation, const std::string& host,
                          std::int32_t pid, std::uint64_t episodes, double mean_return,
                          double epsilon, std::uint64_t writer, std::uint64_t participant) {
  // While the participant that announced `a` is alive, nobody else speaks for it.
  if (a.alive && a.participant != 0 && participant != a.participant) {
    ++a.foreign;
    ++foreign_;
    return false;
  }
  const bool joined = !a.alive || a.announced != incarnation;
  a.announced = incarnation;
  a.participant = participant;
  a.alive = true;
  a.host = host;
  a.pid = pid;
  a.episodes = episodes;
  a.mean_return = mean_return;
  a.epsilon = epsilon;
  a.stats_writer = writer;
  return joined;
}

std::vector<std::int32_t> ActorTable::on_writer_gone(std::uint64_t writer) {
  std::vector<std::int32_t> gone;
  for (auto& [id, a] : actors_)
    if (a.alive && a.stats_writer == writer) {
      a.alive = false;
      gone.push_back(id);
    }
  return gone;
}

std::uint32_t ActorTable::alive() const {
  std::uint32_t n = 0;
  for (const auto& [id, a] : actors_) n += a.alive;
  return n;
}

std::uint32_t ActorTable::sending() const {
  std::uint32_t n = 0;
  for (const auto& [id, a] : actors_) n += a.alive && a.batches > 0;
  return n;
}

std::uint32_t ActorTable::gone() const {
  std::uint32_t n = 0;
  for (const auto& [id, a] : actors_) n += !a.alive && a.stats_writer != 0;
  return n;
}

std::uint64_t ActorTable::episodes() const {
  std::uint64_t n = 0;
  for (const auto& [id, a] : actors_) n += a.episodes;
  return n;
}

double ActorTable::mean_of(double ActorInfo::*field) const {
  double sum = 0.0;
  int n = 0;
  for (const auto& [id, a] : actors_)
    if (a.stats_writer != 0) sum += a.*field, ++n;
  return n ? sum / n : 0.0;
}

}  // namespace buckrl::learner
