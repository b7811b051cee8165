#pragma once
/// The digital platform between a controller and the converter, as on a real MCU: what the
/// ADC reads of each sampled channel (resolution and range, gain and offset error, Gaussian
/// noise), when the duty computed from a period's samples reaches the PWM (computation delay),
/// and the duty the timer can make (DPWM counts). All zero is the ideal sampled controller of
/// the paper: every value passes through unchanged, bit for bit.
///
/// Contract: a Platform is not thread-safe (one per run); read and apply are O(1) and do not
/// allocate; the same config and seed give the same readings.

#include <array>
#include <cmath>
#include <cstdint>
#include <random>
#include <utility>

#include "util/status.hpp"

namespace buckrl::sim {

/// One ADC channel, in the channel's unit (V for vo and Vin, A for iL).
struct AdcChannel {
  int bits = 0;             ///< Resolution; 0 = no quantization (and no clipping).
  double min = 0.0;         ///< Input range, lower end (the channel's unit).
  double max = 0.0;         ///< Input range, upper end; > min when bits > 0.
  double noise_rms = 0.0;   ///< Gaussian noise at the input (the channel's unit, rms).
  double gain_error = 0.0;  ///< Relative gain error: reads (1 + gain_error) x.
  double offset = 0.0;      ///< Offset error (the channel's unit).
  /// -3 dB corner (Hz) of a first-order RC anti-alias filter before the ADC; 0 = none. The
  /// noise, gain and offset errors are those of what the ADC converts, after the filter.
  double filter_hz = 0.0;
  bool ideal() const {
    return bits == 0 && noise_rms == 0.0 && gain_error == 0.0 && offset == 0.0 && filter_hz == 0.0;
  }
  /// The filter's time constant 1 / (2 pi filter_hz) (s); 0 without a filter.
  double filter_tau_s() const;
  /// One step of the quantizer (the channel's unit); 0 when bits == 0.
  double lsb() const;
};

struct PlatformConfig {
  /// When the duty computed from the samples at a period's start reaches the PWM, in periods:
  /// 0 at once (the ideal controller), 1 from the next period (a shadow register loaded at the
  /// period boundary, as most MCUs' PWM timers do), a fraction lands part-way through the
  /// period (the compare register written mid-period).
  double delay_periods = 0.0;
  int dpwm_counts = 0;  ///< Timer counts per period (e.g. 5000 = 100 MHz at 20 kHz); 0 = exact.
  AdcChannel vo, il, vin;
  std::uint64_t seed = 1;  ///< The noise stream.
  bool ideal() const {
    return delay_periods == 0.0 && dpwm_counts == 0 && vo.ideal() && il.ideal() && vin.ideal();
  }
};

/// The ADC channels by their key names ([platform.vo], ...), in the order they are sampled.
inline constexpr std::array<std::pair<const char*, AdcChannel PlatformConfig::*>, 3> kAdcChannels{
    {{"vo", &PlatformConfig::vo}, {"il", &PlatformConfig::il}, {"vin", &PlatformConfig::vin}}};

/// One sample of the three channels (V, A, V): true values, filtered ones or ADC readings.
struct AdcReading {
  double vo_v, il_a, vin_v;
};

/// The output, after an interval of z = h / tau time constants, of a first-order low-pass
/// that started at `y0` while its input moved linearly from `x0` to `x1` (a first-order hold:
/// exact for such an input; within a switching phase iL is linear to a part in L / R_series).
inline double first_order_hold(double y0, double x0, double x1, double z) {
  if (!(z > 1e-12)) return y0 + (x1 - x0);  // the limit as z -> 0
  const double e = std::exp(-z);
  return x1 + (y0 - x0) * e - (x1 - x0) * (1.0 - e) / z;
}

/// The three channels' anti-alias filters (AdcChannel::filter_hz) for a scalar simulation,
/// fed the continuous signals interval by interval (each simulator segment: the switching
/// phases, so the iL ripple reaches the filter as it is). Contract: not thread-safe; O(1), no
/// allocation. A channel without a filter passes its value through unchanged.
class SensorFilter {
 public:
  explicit SensorFilter(const PlatformConfig& c);
  /// Whether any channel has a filter (else advance() need not be called).
  bool any() const { return any_; }
  /// Settles every filter on `x` (output = input: a converter at rest or in steady state).
  void reset(const AdcReading& x) { y_ = x; }
  /// Advances `h_s` seconds over which each signal moved linearly from `from` to `to` (a
  /// jump in a signal, e.g. vo's ESR step at a load step, sits between one call's `to` and the
  /// next call's `from`).
  void advance(const AdcReading& from, const AdcReading& to, double h_s);
  /// What reaches the ADCs when the true values are `x`: the filters' outputs where a channel
  /// has a filter, else `x`'s values.
  AdcReading output(const AdcReading& x) const;

 private:
  double inv_tau_vo_, inv_tau_il_, inv_tau_vin_;  // 1/s; 0 = no filter
  bool any_;
  AdcReading y_{0.0, 0.0, 0.0};
};

/// Ok when `c` is usable, else an error naming the field: delay in [0, 1], bits in [0, 24],
/// a range with max > min where bits > 0, noise >= 0, |gain_error| < 0.5, filter_hz in
/// [0, 10^9], finite values, dpwm_counts in [0, 10^7].
Status validate(const PlatformConfig& c);

class Platform {
 public:
  /// Precondition: validate(c) is ok (throws std::invalid_argument otherwise).
  explicit Platform(const PlatformConfig& c);

  /// Before a run: the committed duty is `committed_duty` (0 from rest; the steady duty for a
  /// converter already running) and the noise stream restarts from the seed.
  void reset(double committed_duty = 0.0);

  /// What the ADC reads of the true value `x` on `channel` (one of config().vo, il, vin).
  double read(const AdcChannel& channel, double x);
  /// The three channels sampled at one instant, vo, iL, then Vin (the noise stream's order).
  AdcReading read_all(double vo_v, double il_a, double vin_v) {
    return {read(c_.vo, vo_v), read(c_.il, il_a), read(c_.vin, vin_v)};
  }
  AdcReading read_all(const AdcReading& x) { return read_all(x.vo_v, x.il_a, x.vin_v); }

  /// The duty the converter sees this period when the controller computed `duty` (in [0, 1])
  /// from this period's samples: quantized to the timer's counts, then delayed. With trailing-
  /// edge PWM and the compare register written at fraction f of the period, the switch, on
  /// from the period's start, opens at the old duty if that came before f, else at
  /// max(f, new duty); f = 1 is the next period's duty.
  double apply(double duty);

  const PlatformConfig& config() const { return c_; }
  /// The duty in the PWM's compare register: what apply() returned for an undelayed platform,
  /// the last commanded (quantized) duty for a delayed one. Later periods of a step apply it.
  double committed() const { return committed_; }

 private:
  PlatformConfig c_;
  double committed_ = 0.0;  // the duty in the PWM's compare register
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_;
};

}  // namespace buckrl::sim
