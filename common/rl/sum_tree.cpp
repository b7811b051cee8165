#include "rl/sum_tree.hpp"

#include <cmath>
#include <stdexcept>

namespace buckrl::rl {

SumTree::SumTree(std::size_t capacity) : capacity_(capacity) {
  if (capacity == 0) throw std::invalid_argument("SumTree capacity must be > 0");
  base_ = 1;
  while (base_ < capacity) base_ <<= 1;
  nodes_.assign(2 * base_, 0.0);
}

bool SumTree::set(std::size_t index, double priority) {
  if (index >= capacity_ || !std::isfinite(priority) || priority < 0.0) return false;
  std::size_t i = base_ + index;
  nodes_[i] = priority;
  // Re-sum each parent from its children rather than adding a delta: no drift accumulates.
  for (i >>= 1; i >= 1; i >>= 1) nodes_[i] = nodes_[2 * i] + nodes_[2 * i + 1];
  return true;
}

std::size_t SumTree::find(double mass) const {
  std::size_t i = 1;
  while (i < base_) {
    const std::size_t left = 2 * i;
    if (mass < nodes_[left] || nodes_[left + 1] <= 0.0) {
      i = left;
    } else {
      mass -= nodes_[left];
      i = left + 1;
    }
  }
  std::size_t leaf = i - base_;
  // Rounding can land on a zero leaf at the far edge: step back to one with mass.
  while (leaf > 0 && nodes_[base_ + leaf] <= 0.0) --leaf;
  return leaf;
}

double SumTree::rebuild() {
  const double old_root = nodes_[1];
  for (std::size_t i = base_ - 1; i >= 1; --i) nodes_[i] = nodes_[2 * i] + nodes_[2 * i + 1];
  return std::abs(old_root - nodes_[1]);
}

double SumTree::leaf_sum() const {
  double s = 0.0;
  for (std::size_t i = 0; i < capacity_; ++i) s += nodes_[base_ + i];
  return s;
}

}  // namespace buckrl::rl
