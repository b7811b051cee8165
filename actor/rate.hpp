#pragma once
/// The actor's side of the backpressure (the learner's is rl::RateLimiter, beside the replay):
/// a token bucket at this actor's share of what the learner consumes, read from LearnerStats.
/// Not thread-safe; every method is O(1) and does not allocate.

#include <cstddef>
#include <cstdint>

namespace buckrl::actor {

class ActorThrottle {
 public:
  /// `num_actors` as the actor was launched (--num-actors); `burst_s` the most the actor may
  /// catch up in one go after a slow spell, in seconds of its allowed rate.
  ActorThrottle(double updates_per_insert, int num_actors, double burst_s = 0.05);

  /// All actors together while the learner fills its replay (env steps/s): about what the
  /// default config's learner consumes once it trains (12 k updates/s x 16 per insert).
  static constexpr double kFillStepsPerS = 200'000;

  /// A LearnerStats sample. Allowed env steps/s = share x updates_per_s / updates_per_insert /
  /// actors, share = clamp(1.2 - owed / max_owed, 0.05, 1.2): 20 % over the learner's pace
  /// when it owes nothing, 5 % at the buffer's edge. actors = max(1, alive, num_actors - gone):
  /// the learner may not have heard every launched actor yet, but one it saw die no longer
  /// shares, so the survivors take up its share at once (dividing by the launched count made
  /// each period allow 0.6 x the last: 6000 -> 63 updates/s within 4 s of one death). Before
  /// the learner trains (nothing heard, or updates_per_s <= 0) the actors share kFillStepsPerS:
  /// unthrottled, one actor sent 500 k transitions/s into a starting learner, and its
  /// keep-last queues dropped a hundred batches.
  void on_learner(double updates_per_s, double owed, double max_owed, std::uint32_t actors_alive,
                  std::uint32_t actors_gone);
  double allowed_steps_per_s() const { return allowed_; }
  /// Charges `steps` env steps taken at `now_s` (a monotonic clock, s) and returns how long the
  /// actor should sleep before taking them (s, in [0, 0.05]).
  double charge(double now_s, std::size_t steps);

 private:
  double per_insert_, burst_s_;
  int num_actors_;
  double allowed_, tokens_ = 0.0, last_s_ = -1.0;
};

}  // namespace buckrl::actor
