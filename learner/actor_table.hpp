#pragma once
/// What the learner knows of its actors, DDS-free: who joined and left (from the stats topic
/// and its liveliness), each incarnation's batch sequence (gaps are batches the keep-last
/// queues dropped), what was refused, and the fleet's episode, return and epsilon figures.
///
/// Contract: not thread-safe; every method O(log actors) except the whole-table sums, which are
/// O(actors); the table never holds more than `max_actors` entries, so forged ids cannot grow it.

#include <cstddef>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace buckrl::learner {

struct ActorInfo {
  std::string host;
  std::int32_t pid = 0;
  bool alive = false;
  std::uint64_t incarnation = 0;  ///< the actor process whose batches are being counted
  std::uint64_t next_seq = 0;
  std::uint64_t dropped = 0;  ///< in this incarnation
  std::uint64_t rejected = 0;
  std::uint64_t batches = 0;
  std::uint64_t acting_version = 0;
  std::uint64_t episodes = 0;
  double mean_return = 0.0, epsilon = 0.0;
  std::uint64_t stats_writer = 0;  ///< transport::SampleMeta::writer of its stats
  std::uint64_t announced = 0;     ///< the incarnation its stats announced (0 = none yet)
  /// The DDS participant (transport::SampleMeta::participant) whose stats announced it: only
  /// its batches move this actor's sequence (0 = unknown: not checked).
  std::uint64_t participant = 0;
  std::uint64_t foreign = 0;  ///< batches and stats under its id from another participant
};

/// What became of one batch's sequence number.
struct SequenceVerdict {
  bool accepted = false;
  bool restarted = false;     ///< a new incarnation of a known actor
  std::uint64_t dropped = 0;  ///< batches missing before this one
  std::string why;            ///< why it was refused
};

class ActorTable {
 public:
  /// A gap no keep-last queue could cause (batches): the batch is refused as forged.
  static constexpr std::uint64_t kMaxGap = 1'000'000;

  explicit ActorTable(std::size_t max_actors = 1024) : max_actors_(max_actors) {}

  /// The entry of actor `id`, made if there is room; null (and counted as refused) for a
  /// negative id or a full table.
  ActorInfo* find_or_add(std::int32_t id);

  /// A batch of actor `a` from process `incarnation` with sequence number `seq`, written by
  /// DDS participant `participant`. A batch from another participant than the one whose stats
  /// announced `a` is refused and counted (`foreign`) without touching `a`'s sequence: a
  /// stranger who copies an incarnation cannot move it. A new incarnation (the actor
  /// restarted, or this learner is new to it) starts counting at its first batch; a repeat, a
  /// step back or a jump beyond kMaxGap is refused.
  SequenceVerdict on_batch(ActorInfo& a, std::uint64_t incarnation, std::uint64_t seq,
                           std::uint64_t weights_version, std::uint64_t participant = 0);
  /// A batch of `a` refused by validation.
  void on_refused(ActorInfo& a);

  /// A stats sample of `a`'s process `incarnation` from DDS writer `writer`; returns true when
  /// `a` (re)joined.
  /// `participant`: the writer's DDS participant, to which `a`'s batches are bound. While that
  /// participant's stats are alive, stats of `a` from another are ignored (counted foreign):
  /// a stranger cannot take over a live actor's id; after its liveliness is lost (a restart)
  /// the next announcement binds anew.
  bool on_stats(ActorInfo& a, std::uint64_t incarnation, const std::string& host, std::int32_t pid,
                std::uint64_t episodes, double mean_return, double epsilon, std::uint64_t writer,
                std::uint64_t participant = 0);
  /// Whether batches of actor `a`'s process `incarnation` may be taken: its stats announced it.
  static bool announced(const ActorInfo& a, std::uint64_t incarnation) {
    return incarnation != 0 && a.announced == incarnation;
  }
  /// Liveliness of stats writer `writer` was lost: the ids of the actors that went.
  std::vector<std::int32_t> on_writer_gone(std::uint64_t writer);

  std::uint32_t alive() const;
  /// Alive actors whose batches have arrived (at least one taken).
  std::uint32_t sending() const;
  /// Known actors whose liveliness was lost and who did not come back.
  std::uint32_t gone() const;
  std::uint64_t episodes() const;
  /// Means over the actors that sent stats (0 if none).
  double mean_return() const { return mean_of(&ActorInfo::mean_return); }
  double mean_epsilon() const { return mean_of(&ActorInfo::epsilon); }
  std::uint64_t dropped() const { return dropped_; }
  std::uint64_t refused() const { return refused_; }
  /// Batches and stats refused for coming from another participant than their actor's.
  std::uint64_t foreign() const { return foreign_; }
  const std::map<std::int32_t, ActorInfo>& actors() const { return actors_; }

 private:
  double mean_of(double ActorInfo::*field) const;

  std::size_t max_actors_;
  std::map<std::int32_t, ActorInfo> actors_;
  std::uint64_t dropped_ = 0, refused_ = 0, foreign_ = 0;
};

}  // namespace buckrl::learner
