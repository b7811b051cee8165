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
  bool ideal() const { return bits == 0 && noise_rms == 0.0 && gain_error == 0.0 && offset == 0.0; }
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

/// One sample of the three channels as the ADCs read them (V, A, V).
struct AdcReading {
  double vo_v, il_a, vin_v;
};

/// Ok when `c` is usable, else an error naming the field: delay in [0, 1], bits in [0, 24],
/// a range with max > min where bits > 0, noise >= 0, |gain_error| < 0.5, finite values,
/// dpwm_counts in [0, 10^7].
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
