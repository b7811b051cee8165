#pragma once
/// The learner's samples-per-insert limiter (Reverb's SampleToInsertRatio with an error
/// buffer), adapted to inserters that cannot be blocked: an actor publishes over DDS and never
/// waits for the learner, so the learner takes every batch and the limiter decides only how
/// many updates the inserts have paid for. Not thread-safe; every method is O(1) and does not
/// allocate.

#include <cstddef>
#include <cstdint>

namespace buckrl::rl {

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

}  // namespace buckrl::rl
