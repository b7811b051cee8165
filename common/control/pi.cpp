#include "control/pi.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace buckrl::control {

Status validate(const PiConfig& c) {
  for (auto [name, v] : {std::pair{"kvp", c.kvp}, {"kvi", c.kvi}, {"kcp", c.kcp}, {"kci", c.kci}})
    if (!std::isfinite(v) || v < 0.0)
      return Status::error(fmt::format("{} must be >= 0 and finite (got {})", name, v));
  if (!std::isfinite(c.vref_v) || c.vref_v <= 0.0)
    return Status::error(fmt::format("vref_v must be > 0 (got {})", c.vref_v));
  if (Status e = validate_current_limits(c.current_min_a, c.current_max_a); !e.ok()) return e;
  if (!std::isfinite(c.sample_period_s) || c.sample_period_s <= 0.0)
    return Status::error(fmt::format("sample_period_s must be > 0 (got {})", c.sample_period_s));
  if (!std::isfinite(c.soft_start_s) || c.soft_start_s < 0.0)
    return Status::error(fmt::format("soft_start_s must be >= 0 (got {})", c.soft_start_s));
  return {};
}

DoubleLoopPi::DoubleLoopPi(const PiConfig& config, std::string name)
    : c_(config), name_(std::move(name)) {
  if (Status e = validate(config); !e.ok()) throw std::invalid_argument("pi: " + e.message());
  soft_start_gain_ = soft_start_step(c_);
}

double soft_start_step(const PiConfig& c) {
  return c.soft_start_s > 0.0 ? -std::expm1(-c.sample_period_s / c.soft_start_s) : 0.0;
}

void DoubleLoopPi::reset() {
  voltage_integral_a_ = 0.0;
  current_integral_ = 0.0;
  iref_a_ = 0.0;
  track_on_update_ = false;
  resume_a_ = std::numeric_limits<double>::quiet_NaN();
  reference_v_ = std::numeric_limits<double>::quiet_NaN();
}

double DoubleLoopPi::voltage_error(const Measurement& m) {
  if (soft_start_gain_ == 0.0) return c_.vref_v - m.vo_v;  // no soft-start: exactly as before
  if (std::isnan(reference_v_)) reference_v_ = std::min(m.vo_v, c_.vref_v);
  reference_v_ += (c_.vref_v - reference_v_) * soft_start_gain_;
  if (std::abs(c_.vref_v - reference_v_) < kSoftStartSnapV) reference_v_ = c_.vref_v;
  return reference_v_ - m.vo_v;
}

namespace {

// One step of a PI integrator with clamping anti-windup. The integral moves by `increment`
// unless the output p + integral would then pass a limit in the direction of `error`; then it
// moves only up to that limit, and never backwards. Testing the limit on the next value alone
// froze the integral short of the limit whenever one step was larger than the headroom left,
// and the loop settled with its output unsaturated and an offset for good (a 100 -> 1000 ->
// 100 W step at kvi 2000 stayed 5.5 V high).
double integrate_clamped(double integral, double increment, double p, double error, double lo,
                         double hi) {
  const double next = integral + increment;
  if (error > 0.0 && p + next > hi) return std::max(integral, hi - p);
  if (error < 0.0 && p + next < lo) return std::min(integral, lo - p);
  return next;
}

}  // namespace

double DoubleLoopPi::resume_integral(const Measurement& m, double ev) const {
  const double from_a = std::isnan(resume_a_) ? m.il_a : resume_a_;
  return std::clamp(from_a, c_.current_min_a, c_.current_max_a) - c_.kvp * ev;
}

double DoubleLoopPi::update(const Measurement& m) {
  const double ts = c_.sample_period_s;
  const double ev = voltage_error(m);
  if (track_on_update_) {
    voltage_integral_a_ = resume_integral(m, ev);
    track_on_update_ = false;
    resume_a_ = std::numeric_limits<double>::quiet_NaN();
  }
  voltage_integral_a_ = integrate_clamped(voltage_integral_a_, c_.kvi * ev * ts, c_.kvp * ev, ev,
                                          c_.current_min_a, c_.current_max_a);
  iref_a_ = std::clamp(c_.kvp * ev + voltage_integral_a_, c_.current_min_a, c_.current_max_a);
  const double ei = iref_a_ - m.il_a;
  current_integral_ =
      integrate_clamped(current_integral_, c_.kci * ei * ts, c_.kcp * ei, ei, 0.0, 1.0);
  return std::clamp(c_.kcp * ei + current_integral_, 0.0, 1.0);
}

double DoubleLoopPi::update_pinned(const Measurement& m, double iref_a) {
  iref_a_ = std::clamp(iref_a, c_.current_min_a, c_.current_max_a);
  voltage_error(m);  // the soft-start's time passes under an override too
  // The voltage integral is set by the next update, from the iL (or resume_at) it sees then.
  resume_a_ = std::numeric_limits<double>::quiet_NaN();
  track_on_update_ = true;
  const double ei = iref_a_ - m.il_a;
  current_integral_ = integrate_clamped(current_integral_, c_.kci * ei * c_.sample_period_s,
                                        c_.kcp * ei, ei, 0.0, 1.0);
  return std::clamp(c_.kcp * ei + current_integral_, 0.0, 1.0);
}

void DoubleLoopPi::preset(const Measurement& m, double iref_a, double duty) {
  reference_v_ = c_.vref_v;  // a controller that had the converter has done the start-up
  iref_a_ = std::clamp(iref_a, c_.current_min_a, c_.current_max_a);
  voltage_integral_a_ = iref_a_ - c_.kvp * (c_.vref_v - m.vo_v);
  current_integral_ = std::clamp(duty, 0.0, 1.0) - c_.kcp * (iref_a_ - m.il_a);
  track_on_update_ = false;
  resume_a_ = std::numeric_limits<double>::quiet_NaN();
}

void DoubleLoopPi::preset_ramped(const Measurement& m, double iref_a, double duty,
                                 double reference_v) {
  preset(m, iref_a, duty);
  if (soft_start_gain_ == 0.0) return;
  reference_v_ = std::min(reference_v, c_.vref_v);
  voltage_integral_a_ = iref_a_ - c_.kvp * (reference_v_ - m.vo_v);
}

ConstantDuty::ConstantDuty(double duty) : duty_(duty) {
  if (!(duty >= 0.0 && duty <= 1.0))
    throw std::invalid_argument(fmt::format("duty must be in [0, 1] (got {})", duty));
}

std::string ConstantDuty::name() const { return fmt::format("duty:{:g}", duty_); }

}  // namespace buckrl::control
