#include "control/pi.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace buckrl::control {

std::string validate(const PiConfig& c) {
  for (auto [name, v] : {std::pair{"kvp", c.kvp}, {"kvi", c.kvi}, {"kcp", c.kcp}, {"kci", c.kci}})
    if (!std::isfinite(v) || v < 0.0)
      return fmt::format("{} must be >= 0 and finite (got {})", name, v);
  if (!std::isfinite(c.vref_v) || c.vref_v <= 0.0)
    return fmt::format("vref_v must be > 0 (got {})", c.vref_v);
  if (!std::isfinite(c.current_max_a) || !std::isfinite(c.current_min_a) ||
      c.current_min_a >= c.current_max_a)
    return fmt::format("current_min_a ({}) must be below current_max_a ({})", c.current_min_a,
                       c.current_max_a);
  if (!std::isfinite(c.sample_period_s) || c.sample_period_s <= 0.0)
    return fmt::format("sample_period_s must be > 0 (got {})", c.sample_period_s);
  return {};
}

DoubleLoopPi::DoubleLoopPi(const PiConfig& config) : c_(config) {
  if (auto e = validate(config); !e.empty()) throw std::invalid_argument("pi: " + e);
}

void DoubleLoopPi::reset() {
  voltage_integral_a_ = 0.0;
  current_integral_ = 0.0;
  iref_a_ = 0.0;
}

double DoubleLoopPi::update(const Measurement& m) {
  const double ts = c_.sample_period_s;
  // Outer loop. Clamping anti-windup: integrate only when that does not push further into the
  // limit the reference is already at.
  const double ev = c_.vref_v - m.vo_v;
  const double iv_next = voltage_integral_a_ + c_.kvi * ev * ts;
  const double iref_free = c_.kvp * ev + iv_next;
  const bool v_high = iref_free > c_.current_max_a && ev > 0.0;
  const bool v_low = iref_free < c_.current_min_a && ev < 0.0;
  if (!v_high && !v_low) voltage_integral_a_ = iv_next;
  iref_a_ = std::clamp(c_.kvp * ev + voltage_integral_a_, c_.current_min_a, c_.current_max_a);

  // Inner loop, the same scheme on the duty limits.
  const double ei = iref_a_ - m.il_a;
  const double ic_next = current_integral_ + c_.kci * ei * ts;
  const double d_free = c_.kcp * ei + ic_next;
  const bool d_high = d_free > 1.0 && ei > 0.0;
  const bool d_low = d_free < 0.0 && ei < 0.0;
  if (!d_high && !d_low) current_integral_ = ic_next;
  return std::clamp(c_.kcp * ei + current_integral_, 0.0, 1.0);
}

ConstantDuty::ConstantDuty(double duty) : duty_(duty) {
  if (!(duty >= 0.0 && duty <= 1.0))
    throw std::invalid_argument(fmt::format("duty must be in [0, 1] (got {})", duty));
}

std::string ConstantDuty::name() const { return fmt::format("duty:{:g}", duty_); }

}  // namespace buckrl::control
