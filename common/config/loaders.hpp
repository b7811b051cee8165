#pragma once
/// Typed sections shared by config and scenario files: [plant], [randomize], [pi].

#include <span>
#include <string>

#include "config/schema.hpp"
#include "config/toml_reader.hpp"
#include "control/pi.hpp"
#include "control/toc.hpp"
#include "sim/plant.hpp"
#include "sim/plant_sampler.hpp"
#include "sim/platform.hpp"
#include "sim/simulator.hpp"

namespace buckrl::config {

/// The [plant] keys but load_resistance_ohm (0 or absent = none, read by read_plant).
std::span<const Key<sim::PlantParams>> plant_keys();
/// The [pi] keys; the cascade law of [actions] takes the first five with the prefix "cascade_".
std::span<const Key<control::PiConfig>> pi_keys();

/// Keys: plant_keys() and load_resistance_ohm. Throws ConfigError naming the key.
sim::PlantParams read_plant(TableReader& t, const sim::PlantParams& defaults);
/// Every [plant] key of `p`, loadable by read_plant.
void write_plant(toml::table& out, const sim::PlantParams& p);

/// Keys: each of vin_v, inductance_h, capacitance_f, load_resistance_ohm, p_cpl_w as a number or
/// [low, high]; max_steady_duty; the parasitics (sim::kParasitics) and [randomize.platform]
/// delay_periods and [randomize.platform.vo|il|vin] noise_rms, gain_error, offset, each a
/// number or [low, high]. Defaults are the nominal values (no randomization).
sim::PlantRanges read_ranges(TableReader& t, const sim::PlantParams& nominal, double p_cpl_w);
/// Every [randomize] key of `r` as [low, high], loadable by read_ranges.
void write_ranges(toml::table& out, const sim::PlantRanges& r);

/// [platform]: delay_periods, dpwm_counts, seed, and one table per ADC channel ([platform.vo],
/// [platform.il], [platform.vin]: bits, min, max, noise_rms, gain_error, offset). Absent keys
/// are the ideal platform's zeros. Throws ConfigError naming the key.
sim::PlatformConfig read_platform(TableReader& t);

/// Every [platform] key of `c`, loadable by read_platform.
void write_platform(toml::table& out, const sim::PlatformConfig& c);
/// The [platform] keys with their units and ranges, for `buckrl config keys`.
std::string platform_key_reference();

/// Keys: pi_keys() (Table II defaults). Throws ConfigError naming the key.
control::PiConfig read_pi(TableReader& t, control::PiConfig defaults);
/// The [toc] keys of a `kind = "toc"` controller file (control/toc.hpp).
std::span<const Key<control::TocConfig>> toc_keys();
/// Keys: toc_keys() over `defaults` (whose pi is kept). Throws ConfigError naming the key.
control::TocConfig read_toc(TableReader& t, control::TocConfig defaults);

}  // namespace buckrl::config
