#include "sim/plant.hpp"

#include <fmt/format.h>

#include <utility>

namespace buckrl::sim {

namespace {
bool positive_finite(double x) { return std::isfinite(x) && x > 0.0; }
}  // namespace

Status validate(const PlantParams& p) {
  if (!positive_finite(p.vin_v))
    return Status::error(fmt::format("vin_v must be > 0 and finite (got {})", p.vin_v));
  if (!positive_finite(p.inductance_h))
    return Status::error(
        fmt::format("inductance_h must be > 0 and finite (got {})", p.inductance_h));
  if (!positive_finite(p.capacitance_f))
    return Status::error(
        fmt::format("capacitance_f must be > 0 and finite (got {})", p.capacitance_f));
  if (std::isnan(p.load_resistance_ohm) || p.load_resistance_ohm <= 0.0)
    return Status::error(fmt::format("load_resistance_ohm must be > 0 (inf for none; got {})",
                                     p.load_resistance_ohm));
  if (!std::isfinite(p.inductor_resistance_ohm) || p.inductor_resistance_ohm < 0.0)
    return Status::error(fmt::format("inductor_resistance_ohm must be >= 0 and finite (got {})",
                                     p.inductor_resistance_ohm));
  for (const auto& [name, value] : {std::pair{"switch_resistance_ohm", p.switch_resistance_ohm},
                                    std::pair{"body_diode_drop_v", p.body_diode_drop_v},
                                    std::pair{"capacitor_esr_ohm", p.capacitor_esr_ohm},
                                    std::pair{"dead_time_s", p.dead_time_s}})
    if (!std::isfinite(value) || value < 0.0)
      return Status::error(fmt::format("{} must be >= 0 and finite (got {})", name, value));
  if (p.dead_time_s > 0.0 && p.topology == Topology::kDiode)
    return Status::error("dead_time_s must be 0 in the diode topology (it has no low-side switch)");
  if (positive_finite(p.switching_frequency_hz) && p.dead_time_s >= 0.1 * p.period_s())
    return Status::error(
        fmt::format("dead_time_s must be under a tenth of the period (got {} s)", p.dead_time_s));
  if (!positive_finite(p.cpl_vmin_v))
    return Status::error(fmt::format("cpl_vmin_v must be > 0 and finite (got {})", p.cpl_vmin_v));
  if (!positive_finite(p.switching_frequency_hz))
    return Status::error(fmt::format("switching_frequency_hz must be > 0 and finite (got {})",
                                     p.switching_frequency_hz));
  return {};
}

Uncertainty lumped_uncertainty(const PlantParams& actual, const SegmentInput& actual_input,
                               const PlantParams& nominal, const SegmentInput& nominal_input,
                               const PlantState& x) {
  double dil = 0, dvo = 0, dil0 = 0, dvo0 = 0;
  PlantState conducting = x;
  conducting.dcm = false;  // eq. (3)-(4) describe continuous conduction
  plant_rhs(actual, actual_input, conducting, dil, dvo);
  plant_rhs(nominal, nominal_input, conducting, dil0, dvo0);
  return {dil - dil0, dvo - dvo0};
}

}  // namespace buckrl::sim
