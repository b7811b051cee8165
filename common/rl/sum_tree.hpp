#pragma once
/// Sum tree over a fixed number of leaves for proportional prioritized sampling.
///
/// Contract (after Reverb's prioritized selector): priorities must be finite and >= 0 (`set`
/// refuses others and leaves the tree unchanged); `set` and `find` are O(log n); no allocation
/// after construction; not thread-safe (the replay that owns it serializes access).
/// Sums are kept in double and every update re-sums the parents from their children, so no
/// drift accumulates from deltas; `rebuild` recomputes all inner nodes and reports how far the
/// root had drifted, which the replay checks periodically as an invariant.

#include <cstdint>
#include <string>
#include <vector>

namespace buckrl::rl {

class SumTree {
 public:
  explicit SumTree(std::size_t capacity);

  std::size_t capacity() const { return capacity_; }
  /// Returns false (and changes nothing) for NaN, infinite or negative priorities.
  bool set(std::size_t index, double priority);
  double get(std::size_t index) const { return nodes_[base_ + index]; }
  double total() const { return nodes_[1]; }
  /// The leaf whose cumulative range holds `mass` in [0, total()); clamps to a leaf with
  /// non-zero priority at the upper edge. Precondition: total() > 0.
  std::size_t find(double mass) const;
  /// Recomputes inner sums from the leaves; returns the absolute drift of the old root.
  double rebuild();
  /// Exact sum of the leaves (O(n)); for drift checks and tests.
  double leaf_sum() const;

 private:
  std::size_t capacity_;
  std::size_t base_;  // index of leaf 0 in nodes_ (a power of two)
  std::vector<double> nodes_;
};

}  // namespace buckrl::rl
