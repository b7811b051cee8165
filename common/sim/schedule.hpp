#pragma once
/// Piecewise-constant signals of time: CPL power P(t) and input voltage Vin(t).

#include <string>
#include <utility>
#include <vector>

#include "util/status.hpp"

namespace buckrl::sim {

/// Steps (time s, value), strictly increasing in time; the first step's value holds before it.
/// Contract: immutable after construction; every query is O(log n) and thread-safe.
class StepSchedule {
 public:
  struct Step {
    double t_s;
    double value;
  };
  StepSchedule() = default;
  explicit StepSchedule(double constant) : steps_{{0.0, constant}} {}
  /// Ok if `steps` is valid (non-empty, finite, strictly increasing times).
  static Status validate(const std::vector<Step>& steps);
  /// Precondition: validate(steps) is empty.
  explicit StepSchedule(std::vector<Step> steps) : steps_(std::move(steps)) {}

  double value_at(double t_s) const;
  /// The first step time strictly inside (t0_s, t1_s), or t1_s if none.
  double next_change(double t0_s, double t1_s) const;
  const std::vector<Step>& steps() const { return steps_; }
  bool empty() const { return steps_.empty(); }

 private:
  std::vector<Step> steps_;
};

}  // namespace buckrl::sim
