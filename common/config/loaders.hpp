#pragma once
/// Typed sections shared by config and scenario files: [plant], [randomize], [pi].

#include "config/toml_reader.hpp"
#include "control/pi.hpp"
#include "sim/plant.hpp"
#include "sim/plant_sampler.hpp"
#include "sim/simulator.hpp"

namespace buckrl::config {

/// Keys: vin_v, inductance_h, capacitance_f, load_resistance_ohm (0 or absent = none),
/// inductor_resistance_ohm, cpl_vmin_v, switching_frequency_hz, topology ("synchronous"|"diode").
sim::PlantParams read_plant(TableReader& t, const sim::PlantParams& defaults);

/// Keys: each of vin_v, inductance_h, capacitance_f, load_resistance_ohm, p_cpl_w as a number or
/// [low, high]; max_steady_duty. Defaults are the nominal values (no randomization).
sim::PlantRanges read_ranges(TableReader& t, const sim::PlantParams& nominal, double p_cpl_w);

/// Keys: kvp, kvi, kcp, kci, current_max_a, current_min_a (Table II defaults).
control::PiConfig read_pi(TableReader& t, control::PiConfig defaults);

}  // namespace buckrl::config
