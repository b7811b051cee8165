#include "sim/platform.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace buckrl::sim {

double AdcChannel::lsb() const { return bits > 0 ? (max - min) / std::ldexp(1.0, bits) : 0.0; }

double AdcChannel::filter_tau_s() const {
  return filter_hz > 0.0 ? 1.0 / (2.0 * std::numbers::pi * filter_hz) : 0.0;
}

namespace {

Status check_channel(const char* name, const AdcChannel& a) {
  if (a.bits < 0 || a.bits > 24)
    return Status::error(fmt::format("{}.bits must be in [0, 24] (got {})", name, a.bits));
  for (double v : {a.min, a.max, a.noise_rms, a.gain_error, a.offset, a.filter_hz})
    if (!std::isfinite(v)) return Status::error(fmt::format("{}: values must be finite", name));
  if (a.bits > 0 && !(a.max > a.min))
    return Status::error(fmt::format("{}.max must exceed {}.min when {}.bits > 0 (got [{}, {}])",
                                     name, name, name, a.min, a.max));
  if (a.noise_rms < 0.0)
    return Status::error(fmt::format("{}.noise_rms must be >= 0 (got {})", name, a.noise_rms));
  if (!(a.filter_hz >= 0.0 && a.filter_hz <= 1e9))
    return Status::error(
        fmt::format("{}.filter_hz must be in [0, 1e9] (got {})", name, a.filter_hz));
  if (!(std::fabs(a.gain_error) < 0.5))
    return Status::error(
        fmt::format("{}.gain_error must be in (-0.5, 0.5) (got {})", name, a.gain_error));
  return {};
}

}  // namespace

Status validate(const PlatformConfig& c) {
  if (!(c.delay_periods >= 0.0 && c.delay_periods <= 1.0))
    return Status::error(fmt::format("delay_periods must be in [0, 1] (got {})", c.delay_periods));
  if (c.dpwm_counts < 0 || c.dpwm_counts > 10'000'000)
    return Status::error(
        fmt::format("dpwm_counts must be in [0, 10000000] (got {})", c.dpwm_counts));
  for (const auto& [name, member] : kAdcChannels)
    if (Status e = check_channel(name, c.*member); !e.ok()) return e;
  return {};
}

Platform::Platform(const PlatformConfig& c) : c_(c), rng_(c.seed) {
  if (Status e = validate(c); !e.ok()) throw std::invalid_argument("platform: " + e.message());
}

void Platform::reset(double committed_duty) {
  committed_ = committed_duty;
  rng_.seed(c_.seed);
  normal_.reset();
}

double Platform::read(const AdcChannel& a, double x) {
  if (a.ideal()) return x;  // bit for bit: no arithmetic on the true value
  double v = (1.0 + a.gain_error) * x + a.offset;
  if (a.noise_rms > 0.0) v += a.noise_rms * normal_(rng_);
  if (a.bits == 0) return v;
  const double lsb = a.lsb();
  const double top = std::ldexp(1.0, a.bits) - 1.0;
  const double code = std::clamp(std::round((v - a.min) / lsb), 0.0, top);
  return a.min + code * lsb;
}

namespace {

double inverse_tau(const AdcChannel& a) { return a.filter_hz > 0.0 ? 1.0 / a.filter_tau_s() : 0.0; }

}  // namespace

SensorFilter::SensorFilter(const PlatformConfig& c)
    : inv_tau_vo_(inverse_tau(c.vo)),
      inv_tau_il_(inverse_tau(c.il)),
      inv_tau_vin_(inverse_tau(c.vin)),
      any_(inv_tau_vo_ > 0.0 || inv_tau_il_ > 0.0 || inv_tau_vin_ > 0.0) {}

void SensorFilter::advance(const AdcReading& from, const AdcReading& to, double h_s) {
  y_.vo_v = first_order_hold(y_.vo_v, from.vo_v, to.vo_v, h_s * inv_tau_vo_);
  y_.il_a = first_order_hold(y_.il_a, from.il_a, to.il_a, h_s * inv_tau_il_);
  y_.vin_v = first_order_hold(y_.vin_v, from.vin_v, to.vin_v, h_s * inv_tau_vin_);
}

AdcReading SensorFilter::output(const AdcReading& x) const {
  return {inv_tau_vo_ > 0.0 ? y_.vo_v : x.vo_v, inv_tau_il_ > 0.0 ? y_.il_a : x.il_a,
          inv_tau_vin_ > 0.0 ? y_.vin_v : x.vin_v};
}

double Platform::apply(double duty) {
  double d = duty;
  if (c_.dpwm_counts > 0) d = std::round(d * c_.dpwm_counts) / c_.dpwm_counts;
  if (c_.delay_periods == 0.0) return committed_ = d;
  const double f = c_.delay_periods;
  const double seen = committed_ < f ? committed_ : std::max(f, d);
  committed_ = d;
  return seen;
}

}  // namespace buckrl::sim
