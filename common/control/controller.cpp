#include "control/controller.hpp"

#include <fmt/format.h>

#include <cmath>

namespace buckrl::control {

Status validate_current_limits(double current_min_a, double current_max_a) {
  if (!std::isfinite(current_max_a) || !std::isfinite(current_min_a) ||
      current_min_a >= current_max_a)
    return Status::error(fmt::format("current_min_a ({}) must be below current_max_a ({})",
                                     current_min_a, current_max_a));
  return {};
}

double charge_balance_load_a(const Measurement& before, double vo_after_v, double duty,
                             double inductance_h, double capacitance_f, double period_s,
                             double loss_v) {
  const double t = period_s, vo = 0.5 * (before.vo_v + vo_after_v);
  const double rise = (before.vin_v - vo - loss_v) / inductance_h;
  const double fall = (vo + loss_v) / inductance_h;
  const double on = duty * t, off = t - on;
  const double area = before.il_a * t + rise * on * on / 2 + rise * on * off - fall * off * off / 2;
  return area / t - capacitance_f * (vo_after_v - before.vo_v) / t;
}

}  // namespace buckrl::control
