#include "sim/schedule.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

namespace buckrl::sim {

Status StepSchedule::validate(const std::vector<Step>& steps) {
  if (steps.empty()) return Status::error("needs at least one step");
  for (size_t i = 0; i < steps.size(); ++i) {
    if (!std::isfinite(steps[i].t_s) || steps[i].t_s < 0.0)
      return Status::error(
          fmt::format("step {} has a time that is negative or not finite ({})", i, steps[i].t_s));
    if (!std::isfinite(steps[i].value))
      return Status::error(fmt::format("step {} has a value that is not finite", i));
    if (i > 0 && steps[i].t_s <= steps[i - 1].t_s)
      return Status::error(fmt::format("step {} at {} s is not after step {} at {} s", i,
                                       steps[i].t_s, i - 1, steps[i - 1].t_s));
  }
  return {};
}

double StepSchedule::value_at(double t_s) const {
  if (steps_.empty()) return 0.0;
  auto it = std::upper_bound(steps_.begin(), steps_.end(), t_s,
                             [](double t, const Step& s) { return t < s.t_s; });
  if (it == steps_.begin()) return steps_.front().value;
  return std::prev(it)->value;
}

double StepSchedule::next_change(double t0_s, double t1_s) const {
  auto it = std::upper_bound(steps_.begin(), steps_.end(), t0_s,
                             [](double t, const Step& s) { return t < s.t_s; });
  if (it != steps_.end() && it->t_s < t1_s) return it->t_s;
  return t1_s;
}

}  // namespace buckrl::sim
