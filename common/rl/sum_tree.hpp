#pragma once
/// Sum tree over a fixed number of leaves for proportional prioritized sampling.
///
/// An 8-ary tree stored level by level: the 8 children of a node are contiguous and fill one
/// 64-byte cache line, so a descent over 1e6 leaves touches 7 lines instead of the 20 of a
/// binary tree. Beside the node values it keeps each sibling group's inclusive prefix sums, so
/// a descent picks its child with 8 independent comparisons (vectorizable) instead of a chain
/// of dependent additions. Contract (after Reverb's prioritized selector): priorities must be
/// finite and
/// >= 0 (`set` refuses others and leaves the tree unchanged); `set` and `find` are
/// O(log_8 n); no allocation after construction; not thread-safe (the replay that owns it
/// serializes access). Sums are kept in double and every update re-sums each parent from its
/// children, so no drift accumulates from deltas; `rebuild` recomputes all inner nodes and
/// reports how far the root had drifted, which the replay checks periodically.

#include <cstddef>
#include <memory>
#include <vector>

#include "rl/huge_alloc.hpp"

namespace buckrl::rl {

class SumTree {
 public:
  static constexpr std::size_t kFanout = 8;

  explicit SumTree(std::size_t capacity);

  std::size_t capacity() const { return capacity_; }
  /// Returns false (and changes nothing) for NaN, infinite or negative priorities.
  bool set(std::size_t index, double priority);
  double get(std::size_t index) const { return nodes_[leaf_base_ + index]; }
  double total() const { return nodes_[0]; }
  /// The leaf whose cumulative range holds `mass` in [0, total()); steps back to a leaf with
  /// non-zero priority at the upper edge. Precondition: total() > 0.
  std::size_t find(double mass) const;
  /// `find` for many masses, descending them level by level so the memory loads of different
  /// descents overlap. `node_scratch` holds n entries. O(n log_8 capacity).
  void find_batch(const double* mass, std::size_t n, std::size_t* node_scratch,
                  std::size_t* out) const;
  /// Recomputes inner sums from the leaves; returns the absolute drift of the old root.
  double rebuild();
  /// Exact sum of the leaves (O(n)); for drift checks and tests.
  double leaf_sum() const;

 private:
  std::size_t capacity_;
  std::size_t levels_ = 0;     // edges from root to leaves
  std::size_t leaf_base_ = 0;  // index of leaf 0
  std::vector<std::size_t> level_start_;
  void refresh_prefix(std::size_t level, std::size_t group_first);

  std::unique_ptr<void, FreeDeleter> memory_, prefix_memory_;
  double* nodes_ = nullptr;   // node values, level by level
  double* prefix_ = nullptr;  // same layout: inclusive prefix sums within each sibling group
  std::size_t num_nodes_ = 0;
};

}  // namespace buckrl::rl
