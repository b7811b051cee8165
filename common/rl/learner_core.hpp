#pragma once
/// The learning side of training, DDS-free: the DQN, its prioritized replay and the
/// samples-per-insert rate limiter, with one insert path and one update loop for the local
/// trainer and the distributed learner.
///
/// Contract: not thread-safe. `insert` is O(log capacity); `train` runs at most `max_updates`
/// updates, each O(batch x network), without allocating after the first. Every replay status
/// is checked: a failed sample or priority update stops `train` and is returned.

#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "rl/dqn.hpp"
#include "rl/rate_limiter.hpp"
#include "rl/replay.hpp"

namespace buckrl::rl {

struct LearnerCoreConfig {
  DqnConfig dqn;
  ReplayConfig replay;
  std::uint64_t replay_seed = 0;
  std::size_t batch_size = 256;
  double updates_per_insert = 0.0625;  ///< batch size / samples per insert
  std::uint64_t min_replay = 10'000;   ///< transitions before the first update
  double max_owed_updates = 1e18;      ///< the limiter's buffer (a local trainer has none)
};

/// Means over the updates since the last take_means().
struct UpdateMeans {
  long updates = 0;
  double loss = 0.0, mean_q = 0.0, grad_norm = 0.0;
};

class LearnerCore {
 public:
  /// Throws std::invalid_argument for a bad limiter setting (see RateLimiter).
  LearnerCore(const LearnerCoreConfig& c, std::unique_ptr<Critic> online);

  /// Inserts one transition (priority: the replay's current maximum if absent). The limiter is
  /// paid for the accepted inserts at the next `train`, all at once with the replay's size
  /// then: a round that leaves the replay below min_replay buys nothing, one that leaves it at
  /// or above pays for all its inserts (RateLimiter::inserted). A refused transition (NaN, bad
  /// shape, negative priority) is not paid for.
  Status insert(const TransitionView& t, std::optional<double> priority = {});

  /// Runs up to `max_updates` updates, as many as the inserts have paid for, calling
  /// `after(updates_so_far)` after each (validation, checkpoints, publishing). Returns the
  /// first failing replay status, else ok; `done` (if given) gets the number run.
  template <class After>
  Status train(int max_updates, After&& after, int* done = nullptr) {
    settle();
    int k = 0;
    Status st;
    for (; k < max_updates && limiter_.can_update(replay_.size()); ++k) {
      if (st = update_once(); !st.ok()) break;
      after(dqn_.updates());
    }
    if (done) *done = k;
    return st;
  }

  /// Means since the last call, and a reset.
  UpdateMeans take_means();

  Dqn& dqn() { return dqn_; }
  const Dqn& dqn() const { return dqn_; }
  PrioritizedReplay& replay() { return replay_; }
  const PrioritizedReplay& replay() const { return replay_; }
  /// The limiter, with every accepted insert paid for.
  const RateLimiter& limiter() {
    settle();
    return limiter_;
  }

 private:
  Status update_once();
  void settle() {
    if (unpaid_ > 0) limiter_.inserted(unpaid_, replay_.size());
    unpaid_ = 0;
  }

  LearnerCoreConfig c_;
  Dqn dqn_;
  PrioritizedReplay replay_;
  RateLimiter limiter_;
  Batch batch_;
  Vector td_;
  UpdateMeans sums_;
  std::size_t unpaid_ = 0;  // accepted inserts the limiter has not been told of
};

}  // namespace buckrl::rl
