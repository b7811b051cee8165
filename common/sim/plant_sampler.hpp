#pragma once
/// Randomized plants for training and robustness studies: uniform draws of L, C, Vin, R and the
/// CPL power from configured ranges, rejecting draws no buck could regulate.

#include <cstdint>
#include <random>
#include <string>

#include "sim/plant.hpp"
#include "util/status.hpp"

namespace buckrl::sim {

/// Closed interval [lo, hi]; lo == hi is a fixed value.
struct Range {
  double lo = 0.0;
  double hi = 0.0;
  bool fixed() const { return lo == hi; }
};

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
};

/// Ok when `r` is usable, else an error naming the field and the reason.
Status validate(const PlantRanges& r);

struct PlantDraw {
  PlantParams plant;
  double p_cpl_w = 0.0;  ///< Initial CPL power (W).
};

/// Contract: deterministic for a given seed; `sample` is O(1) expected (bounded retries) and
/// not thread-safe (one sampler per environment). Seed per environment = base seed + env id.
class PlantSampler {
 public:
  PlantSampler(const PlantParams& nominal, const PlantRanges& ranges, double vref_v,
               std::uint64_t seed);
  /// Draws a plant that can hold `vref_v`; throws std::runtime_error if 1000 draws in a row
  /// were rejected (the ranges admit almost no physical plant).
  PlantDraw sample();
  /// Why a draw would be refused, or empty if it is fine.
  std::string reject_reason(const PlantDraw& d) const;
  std::uint64_t rejected() const { return rejected_; }

 private:
  double uniform(const Range& r);

  PlantParams nominal_;
  PlantRanges ranges_;
  double vref_v_;
  std::mt19937_64 rng_;
  std::uint64_t rejected_ = 0;
};

}  // namespace buckrl::sim
