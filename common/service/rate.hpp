#pragma once
/// Backpressure between actors and the learner, on both sides of the wire.
///
/// RateLimiter is the learner's samples-per-insert limiter (Reverb's SampleToInsertRatio with
/// an error buffer), adapted to inserters that cannot be blocked: an actor publishes over DDS
/// and never waits for the learner, so the learner takes every batch and the limiter decides
/// only how many updates the inserts have paid for. ActorThrottle is the actor's side: a
/// token bucket at its share of what the learner consumes, read from LearnerStats.
/// Neither is thread-safe; every method is O(1) and does not allocate.

#include <cstddef>
#include <cstdint>

namespace buckrl::service {

class RateLimiter {
 public:
  /// `updates_per_insert` > 0 (samples per insert / batch size), `min_replay` transitions
  /// before the first update, `max_owed_updates` > 0 the error buffer.
  RateLimiter(double updates_per_insert, std::uint64_t min_replay, double max_owed_updates);

  /// Records `n` transitions inserted, the replay holding `replay_size` after them. Inserts
  /// before the replay reaches min_replay are not owed; beyond the buffer they are kept but
  /// not paid for (samples per insert falls below the target, never above it).
  void inserted(std::size_t n, std::uint64_t replay_size);
  /// True when one more update is paid for and the replay is warm.
  bool can_update(std::uint64_t replay_size) const;
  /// Records one update; requires can_update().
  void updated();
  /// Updates owed to the inserts so far, in [0, max_owed_updates].
  double owed() const { return owed_; }
  double max_owed() const { return max_owed_; }

 private:
  double per_insert_, max_owed_;
  std::uint64_t min_replay_;
  double owed_ = 0.0;
};

class ActorThrottle {
 public:
  /// `num_actors` as the actor was launched (--num-actors); `burst_s` the most the actor may
  /// catch up in one go after a slow spell, in seconds of its allowed rate.
  ActorThrottle(double updates_per_insert, int num_actors, double burst_s = 0.05);

  /// A LearnerStats sample. Allowed env steps/s = share x updates_per_s / updates_per_insert /
  /// actors, share = clamp(1.2 - owed / max_owed, 0.05, 1.2): 20 % over the learner's pace
  /// when it owes nothing, 5 % at the buffer's edge; actors = max(1, alive, num_actors), since
  /// the learner may not have heard every actor yet. A learner not yet training
  /// (updates_per_s <= 0) leaves the actor unthrottled.
  void on_learner(double updates_per_s, double owed, double max_owed, std::uint32_t actors_alive);
  /// 0 = unthrottled.
  double allowed_steps_per_s() const { return allowed_; }
  /// Charges `steps` env steps taken at `now_s` (a monotonic clock, s) and returns how long the
  /// actor should sleep before taking them (s, in [0, 0.05]).
  double charge(double now_s, std::size_t steps);

 private:
  double per_insert_, burst_s_;
  int num_actors_;
  double allowed_ = 0.0, tokens_ = 0.0, last_s_ = -1.0;
};

}  // namespace buckrl::service
