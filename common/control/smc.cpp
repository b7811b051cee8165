#include "control/smc.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace buckrl::control {

SmcConfig SmcConfig::for_plant(const sim::PlantParams& p, double vref_v) {
  SmcConfig c;
  c.vref_v = vref_v;
  c.inductance_h = p.inductance_h;
  c.capacitance_f = p.capacitance_f;
  c.sample_period_s = p.period_s();
  return c;
}

Status validate(const SmcConfig& c) {
  for (auto [n, v] : {std::pair{"vref_v", c.vref_v},
                      {"inductance_h", c.inductance_h},
                      {"capacitance_f", c.capacitance_f},
                      {"sample_period_s", c.sample_period_s},
                      {"lambda_per_s", c.lambda_per_s}})
    if (!(v > 0.0) || !std::isfinite(v))
      return Status::error(fmt::format("{} must be > 0 (got {})", n, v));
  if (!(c.lambda_i_per_s2 >= 0.0) || !std::isfinite(c.lambda_i_per_s2))
    return Status::error("lambda_i_per_s2 must be >= 0");
  if (!(c.integral_band_v > 0.0)) return Status::error("integral_band_v must be > 0");
  if (!(c.kappa > 0.0 && c.kappa <= 1.0)) return Status::error("kappa must be in (0, 1]");
  if (!(c.observer_gain > 0.0 && c.observer_gain <= 1.0))
    return Status::error("observer_gain must be in (0, 1]");
  if (Status e = validate_current_limits(c.current_min_a, c.current_max_a); !e.ok()) return e;
  return {};
}

SlidingModeController::SlidingModeController(const SmcConfig& c, std::string name)
    : c_(c), name_(std::move(name)) {
  if (Status e = validate(c); !e.ok()) throw std::invalid_argument("smc: " + e.message());
}

void SlidingModeController::reset() {
  first_ = true;
  io_hat_a_ = integral_v_s_ = iref_a_ = 0.0;
  duty_prev_ = 0.0;
}

double SlidingModeController::update(const Measurement& m) {
  const double t = c_.sample_period_s, l = c_.inductance_h, cap = c_.capacitance_f;
  if (!first_) {
    // The charge the load took over the last period: io = mean iL - C dvo / T.
    const double io_meas = charge_balance_load_a({0.0, vo_prev_v_, il_prev_a_, vin_prev_v_}, m.vo_v,
                                                 duty_prev_, l, cap, t);
    io_hat_a_ += c_.observer_gain * (io_meas - io_hat_a_);
  }
  first_ = false;
  const double e = c_.vref_v - m.vo_v;
  auto surface = [&](double integral) {
    return io_hat_a_ + cap * (c_.lambda_per_s * e + c_.lambda_i_per_s2 * integral);
  };
  // Conditional integration: not while the surface is saturated in the error's direction.
  const double iref_free = surface(integral_v_s_);
  const bool high = iref_free >= c_.current_max_a && e > 0.0;
  const bool low = iref_free <= c_.current_min_a && e < 0.0;
  if (!high && !low && std::abs(e) < c_.integral_band_v) integral_v_s_ += e * t;
  iref_a_ = std::clamp(surface(integral_v_s_), c_.current_min_a, c_.current_max_a);
  const double d = m.vin_v > 0.0 ? (m.vo_v + c_.kappa * l * (iref_a_ - m.il_a) / t) / m.vin_v : 0.0;
  duty_prev_ = std::clamp(d, 0.0, 1.0);
  vo_prev_v_ = m.vo_v;
  il_prev_a_ = m.il_a;
  vin_prev_v_ = m.vin_v;
  return duty_prev_;
}

}  // namespace buckrl::control
