#pragma once
/// Randomized plants for training and robustness studies: uniform draws of L, C, Vin, R and the
/// CPL power from configured ranges, rejecting draws no buck could regulate.

#include <array>
#include <cstdint>
#include <optional>
#include <random>
#include <string>
#include <tuple>
#include <utility>

#include "sim/plant.hpp"
#include "sim/platform.hpp"
#include "util/status.hpp"

namespace buckrl::sim {

/// Closed interval [lo, hi]; lo == hi is a fixed value.
struct Range {
  double lo = 0.0;
  double hi = 0.0;
  bool fixed() const { return lo == hi; }
};

/// A range to draw from, or absent: the nominal value, drawing nothing.
using MaybeRange = std::optional<Range>;

/// The randomized errors of one ADC channel (the channel's unit; gain_error relative).
struct AdcRanges {
  MaybeRange noise_rms, gain_error, offset, filter_hz;
};

/// Each AdcRanges member by its key name, with the AdcChannel member it draws.
inline constexpr std::array<std::tuple<const char*, MaybeRange AdcRanges::*, double AdcChannel::*>,
                            4>
    kAdcErrors{{{"noise_rms", &AdcRanges::noise_rms, &AdcChannel::noise_rms},
                {"gain_error", &AdcRanges::gain_error, &AdcChannel::gain_error},
                {"offset", &AdcRanges::offset, &AdcChannel::offset},
                {"filter_hz", &AdcRanges::filter_hz, &AdcChannel::filter_hz}}};

/// The randomized digital platform: computation delay (periods) and the ADCs' errors. Bits,
/// ranges, DPWM counts and the seed stay the nominal platform's.
struct PlatformRanges {
  MaybeRange delay_periods;
  AdcRanges vo, il, vin;
  /// Whether any range is set (a platform is drawn at all).
  bool any() const;
};

/// The ADC ranges by their key names, with the PlatformConfig channel each draws (kAdcChannels'
/// order).
inline constexpr std::array<
    std::tuple<const char*, AdcRanges PlatformRanges::*, AdcChannel PlatformConfig::*>, 3>
    kAdcRanges{{{"vo", &PlatformRanges::vo, &PlatformConfig::vo},
                {"il", &PlatformRanges::il, &PlatformConfig::il},
                {"vin", &PlatformRanges::vin, &PlatformConfig::vin}}};

/// Ranges of the randomized plant space. Resistance: a range of R (ohm), or none when
/// `resistive_load` is false (pure CPL, as in the paper).
struct PlantRanges {
  Range vin_v{200.0, 200.0};
  Range inductance_h{2e-3, 2e-3};
  Range capacitance_f{150e-6, 150e-6};
  bool resistive_load = false;
  Range load_resistance_ohm{1e3, 1e3};
  Range p_cpl_w{300.0, 300.0};
  /// Highest steady duty a draw may need at Vref: headroom for regulation (buck: d = Vo/Vin).
  double max_steady_duty = 0.9;
  /// The power stage's parasitics (kParasitics), each absent (the nominal's) or a range.
  MaybeRange inductor_resistance_ohm, switch_resistance_ohm, dead_time_s, body_diode_drop_v,
      capacitor_esr_ohm;
  PlatformRanges platform;
  /// Whether any parasitic has a range.
  bool any_parasitic() const;
};

/// The parasitic ranges by their key names, with the PlantParams member each draws.
inline constexpr std::array<
    std::tuple<const char*, MaybeRange PlantRanges::*, double PlantParams::*>, 5>
    kParasitics{
        {{"inductor_resistance_ohm", &PlantRanges::inductor_resistance_ohm,
          &PlantParams::inductor_resistance_ohm},
         {"switch_resistance_ohm", &PlantRanges::switch_resistance_ohm,
          &PlantParams::switch_resistance_ohm},
         {"dead_time_s", &PlantRanges::dead_time_s, &PlantParams::dead_time_s},
         {"body_diode_drop_v", &PlantRanges::body_diode_drop_v, &PlantParams::body_diode_drop_v},
         {"capacitor_esr_ohm", &PlantRanges::capacitor_esr_ohm, &PlantParams::capacitor_esr_ohm}}};

/// `to` with the parasitics (kParasitics) of `from`, everything else its own.
void copy_parasitics(const PlantParams& from, PlantParams& to);
/// Whether `p` has any nonzero parasitic.
bool has_parasitics(const PlantParams& p);

/// Ok when `r` is usable, else an error naming the field and the reason.
Status validate(const PlantRanges& r);
/// Ok when every platform drawn from `r` is valid (delay in [0, 1], noise >= 0, ...).
Status validate(const PlatformRanges& r);

struct PlantDraw {
  PlantParams plant;
  double p_cpl_w = 0.0;     ///< Initial CPL power (W).
  PlatformConfig platform;  ///< The digital platform it is controlled through.
};

/// Contract: deterministic for a given seed; `sample` is O(1) expected (bounded retries) and
/// not thread-safe (one sampler per environment). Seed per environment = base seed + env id.
class PlantSampler {
 public:
  /// Ranges that are absent or fixed draw no random number: the same stream as without them.
  PlantSampler(const PlantParams& nominal, const PlantRanges& ranges, double vref_v,
               std::uint64_t seed, const PlatformConfig& platform = {});
  /// Draws a plant that can hold `vref_v`; throws std::runtime_error if 1000 draws in a row
  /// were rejected (the ranges admit almost no physical plant).
  PlantDraw sample();
  /// Why a draw would be refused, or empty if it is fine.
  std::string reject_reason(const PlantDraw& d) const;
  std::uint64_t rejected() const { return rejected_; }

 private:
  double uniform(const Range& r);
  void draw_parasitics(PlantParams& p);
  void draw_platform(PlatformConfig& c);

  PlantParams nominal_;
  PlatformConfig platform_;
  PlantRanges ranges_;
  double vref_v_;
  std::mt19937_64 rng_;
  std::uint64_t rejected_ = 0;
};

}  // namespace buckrl::sim
