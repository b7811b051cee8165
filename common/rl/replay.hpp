#pragma once
/// Prioritized experience replay in one preallocated block: one 64-byte-aligned row per slot
/// holding obs, next_obs, reward, discount and action, so a sampled item costs one memory
/// access rather than one per field.
///
/// Contract: capacity and row sizes are fixed at construction; `insert`, `sample` and
/// `update_priorities` never allocate; FIFO eviction at capacity; not thread-safe (the learner
/// serializes access). Priorities follow Schaul et al.: P(i) = p_i^alpha / sum_k p_k^alpha,
/// importance weights w_i = (N P(i))^-beta normalized by the batch maximum. New items enter at
/// the running maximum priority unless one is supplied. NaN, infinite and negative priorities
/// are refused with a status and change nothing. Uniform sampling is the alpha = 0 special case
/// made explicit by `ReplayConfig::prioritized = false`.

#include <cstdint>
#include <memory>
#include <optional>
#include <random>
#include <span>
#include <string>
#include <vector>

#include "rl/huge_alloc.hpp"
#include "rl/sum_tree.hpp"
#include "util/status.hpp"

namespace buckrl::rl {

struct ReplayConfig {
  std::size_t capacity = 1'000'000;
  bool prioritized = true;
  double alpha = 0.6;                  ///< Priority exponent.
  double beta0 = 0.4;                  ///< Importance exponent at the start, annealed to 1.
  std::uint64_t beta_steps = 200'000;  ///< Updates over which beta goes from beta0 to 1.
  double priority_eps = 1e-6;          ///< Added to |TD error| so no item becomes unsampleable.
};
Status validate(const ReplayConfig& c);

/// One transition as stored: n-step reward and discount (gamma^k, 0 when terminal).
struct TransitionView {
  std::span<const float> obs;
  std::int32_t action = 0;
  float reward = 0.0f;
  float discount = 0.0f;  ///< gamma^k for bootstrapping; 0 if the episode terminated.
  std::span<const float> next_obs;
};

/// A sampled minibatch: rows copied out into preallocated matrices (row-major, one per item).
struct Batch {
  std::size_t size = 0;
  int obs_dim = 0;
  std::vector<float> obs, next_obs;  // size * obs_dim
  std::vector<std::int32_t> action;
  std::vector<float> reward, discount, weight;
  std::vector<std::uint64_t> index;  // slot ids for update_priorities
  void resize(std::size_t n, int dim);
};

class PrioritizedReplay {
 public:
  PrioritizedReplay(const ReplayConfig& config, int obs_dim, std::uint64_t seed);

  std::size_t size() const { return size_; }
  std::size_t capacity() const { return config_.capacity; }
  int obs_dim() const { return obs_dim_; }
  std::uint64_t inserted() const { return inserted_; }
  double max_priority() const { return max_priority_; }

  /// Appends `t` (evicting the oldest at capacity) at `priority` (|TD error|-like, >= 0), or at
  /// the running maximum when none is given. O(log n). Refuses wrong sizes, non-finite values
  /// and NaN or negative priorities, changing nothing.
  Status insert(const TransitionView& t, std::optional<double> priority = std::nullopt);
  /// Fills `out` with `n` items drawn with replacement (stratified over the priority mass) and
  /// their importance weights for exponent `beta`. O(n log N). Precondition: size() > 0.
  Status sample(std::size_t n, double beta, Batch& out);
  /// Sets the priorities of sampled slots from |TD error|: p = (|delta| + eps). Slots that have
  /// been overwritten since sampling are still updated (as Reverb does, they are valid slots).
  Status update_priorities(std::span<const std::uint64_t> index, std::span<const float> td_abs);
  /// beta annealed linearly from beta0 to 1 over beta_steps updates.
  double beta(std::uint64_t update) const;
  /// Checks the tree's root against an exact re-summation; rebuilds and returns the drift.
  double check_and_rebuild();

  /// The transition in `slot` (< size()), viewing the block; for checkpoints and tests.
  TransitionView row(std::size_t slot) const;
  double leaf_priority(std::size_t slot) const;  ///< Raw priority p (before ^alpha).
  std::size_t next_slot() const { return next_; }
  /// The sampler's random state as text, so a resumed run samples as the original would.
  std::string rng_state() const;
  /// Restores state written from the accessors above (checkpoint load). Sizes must match.
  Status restore(std::size_t size, std::size_t next, std::uint64_t inserted, double max_priority,
                 std::span<const float> obs, std::span<const float> next_obs,
                 std::span<const std::int32_t> action, std::span<const float> reward,
                 std::span<const float> discount, std::span<const double> priority,
                 const std::string& rng_state);

 private:
  double scaled(double p) const;  // p^alpha (or 1 when uniform)

  ReplayConfig config_;
  int obs_dim_;
  float* row_ptr(std::size_t slot) const {
    return static_cast<float*>(block_.get()) + slot * stride_;
  }

  std::size_t stride_;  // floats per row, a multiple of 16 (64 bytes)
  std::unique_ptr<void, FreeDeleter> block_;
  std::vector<double> priority_;  // raw p per slot
  SumTree tree_;
  std::size_t size_ = 0, next_ = 0;
  std::uint64_t inserted_ = 0;
  double max_priority_ = 1.0;
  std::mt19937_64 rng_;
  std::vector<double> mass_;  // sample scratch
  std::vector<std::size_t> node_, slot_;
};

}  // namespace buckrl::rl
