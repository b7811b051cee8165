#include "rl/sum_tree.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <new>
#include <stdexcept>

namespace buckrl::rl {

// Layout: level l occupies [level_start_[l], level_start_[l] + 8^l); node i at level l has its
// children at level_start_[l+1] + 8 (i - level_start_[l]). The +7 padding before level 1 puts
// every group of 8 siblings on a 64-byte boundary.
SumTree::SumTree(std::size_t capacity) : capacity_(capacity) {
  if (capacity == 0) throw std::invalid_argument("SumTree capacity must be > 0");
  std::size_t width = 1;
  while (width < capacity) {
    width *= kFanout;
    ++levels_;
  }
  std::size_t pos = 0, w = 1;
  for (std::size_t l = 0; l <= levels_; ++l) {
    level_start_.push_back(pos);
    pos += w;
    if (l == 0) pos += kFanout - 1;  // align the sibling groups below the root
    w *= kFanout;
  }
  num_nodes_ = pos;
  leaf_base_ = level_start_.back();
  memory_ = allocate_zeroed_huge(num_nodes_ * sizeof(double));
  nodes_ = static_cast<double*>(memory_.get());
  prefix_memory_ = allocate_zeroed_huge(num_nodes_ * sizeof(double));
  prefix_ = static_cast<double*>(prefix_memory_.get());
}

void SumTree::refresh_prefix(std::size_t level, std::size_t group_first) {
  const double* v = &nodes_[level_start_[level] + group_first];
  double* p = &prefix_[level_start_[level] + group_first];
  double acc = 0.0;
  for (std::size_t k = 0; k < kFanout; ++k) p[k] = (acc += v[k]);
}

bool SumTree::set(std::size_t index, double priority) {
  if (index >= capacity_ || !std::isfinite(priority) || priority < 0.0) return false;
  nodes_[leaf_base_ + index] = priority;
  std::size_t offset = index;  // position within its level
  for (std::size_t l = levels_; l > 0; --l) {
    const std::size_t group = offset / kFanout * kFanout;
    refresh_prefix(l, group);
    offset /= kFanout;
    // A parent is its children's sum: the group's last prefix, re-summed, not adjusted.
    nodes_[level_start_[l - 1] + offset] = prefix_[level_start_[l] + group + kFanout - 1];
  }
  return true;
}

std::size_t SumTree::find(double mass) const {
  std::size_t out, node;
  find_batch(&mass, 1, &node, &out);
  return out;
}

void SumTree::find_batch(const double* mass, std::size_t n, std::size_t* offset,
                         std::size_t* out) const {
  constexpr std::size_t kStripe = 64;
  double rest[kStripe];
  for (std::size_t s0 = 0; s0 < n; s0 += kStripe) {
    const std::size_t m = std::min(kStripe, n - s0);
    for (std::size_t k = 0; k < m; ++k) {
      offset[s0 + k] = 0;
      rest[k] = mass[s0 + k];
    }
    for (std::size_t l = 1; l <= levels_; ++l) {
      for (std::size_t k = 0; k < m; ++k) {
        const std::size_t first = offset[s0 + k] * kFanout;
        const double* c = &prefix_[level_start_[l] + first];
        // Branch-free choice: j = how many of the group's prefix sums r has passed; the eight
        // comparisons are independent (the compiler vectorizes them).
        double r = rest[k];
        std::size_t j = 0;
        for (std::size_t q = 0; q < kFanout; ++q) j += r >= c[q];
        j = std::min(j, kFanout - 1);  // r at or past the group total: rounding at the edge
        double below = j ? c[j - 1] : 0.0;
        // Never a zero-mass child: step back to the nearest one with mass.
        while (j > 0 && c[j] <= below) {
          --j;
          below = j ? c[j - 1] : 0.0;
          r = c[j] - (c[j] - below) * 1e-12;  // just inside child j's range
        }
        r -= below;
        rest[k] = r;
        offset[s0 + k] = first + j;
        // Ask for this item's next group now: it lands while the stripe's other items descend.
        if (l < levels_) __builtin_prefetch(&prefix_[level_start_[l + 1] + (first + j) * kFanout]);
      }
    }
    for (std::size_t k = 0; k < m; ++k) {
      std::size_t leaf = std::min(offset[s0 + k], capacity_ - 1);
      while (leaf > 0 && nodes_[leaf_base_ + leaf] <= 0.0) --leaf;
      out[s0 + k] = leaf;
    }
  }
}

double SumTree::rebuild() {
  const double old_root = nodes_[0];
  std::size_t width = 1;
  for (std::size_t l = 0; l < levels_; ++l) width *= kFanout;  // leaves at the bottom level
  for (std::size_t l = levels_; l > 0; --l) {
    const std::size_t parents = width / kFanout;
    for (std::size_t p = 0; p < parents; ++p) {
      double s = 0.0;
      for (std::size_t k = 0; k < kFanout; ++k) s += nodes_[level_start_[l] + p * kFanout + k];
      nodes_[level_start_[l - 1] + p] = s;
    }
    width = parents;
  }
  std::size_t groups_width = kFanout;
  for (std::size_t l = 1; l <= levels_; ++l, groups_width *= kFanout)
    for (std::size_t g = 0; g < groups_width; g += kFanout) refresh_prefix(l, g);
  return std::abs(old_root - nodes_[0]);
}

double SumTree::leaf_sum() const {
  double s = 0.0;
  for (std::size_t i = 0; i < capacity_; ++i) s += nodes_[leaf_base_ + i];
  return s;
}

}  // namespace buckrl::rl
