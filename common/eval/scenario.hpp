#pragma once
/// Evaluation scenarios: a plant, a CPL power schedule, optional Vin steps, a horizon; loaded
/// from TOML files in the data directory (`deploy/scenarios/NAME.toml`) or from a path.

#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "control/pi.hpp"
#include "sim/plant.hpp"
#include "sim/platform.hpp"
#include "sim/schedule.hpp"

namespace buckrl::eval {

struct Scenario {
  std::string name;
  std::string description;
  std::string file;
  double t_end_s = 0.2;      ///< Horizon (s).
  double vref_v = 100.0;     ///< Voltage reference (V).
  sim::PlantParams plant;    ///< The plant that runs.
  sim::PlantParams nominal;  ///< The model the controller was designed for (d1, d2 reference).
  std::optional<double> nominal_p_cpl_w;  ///< Nominal CPL (W); unset = the scheduled power.
  sim::StepSchedule load_w;               ///< CPL power (W) over time.
  sim::StepSchedule vin_v;                ///< Input voltage (V) over time.
  control::PiConfig pi;                   ///< PI gains for this scenario ([pi] overrides Table II).
  /// The converter's inductor current rating (A): every controller is held to it (the PI's
  /// clamp by default). A peak above it by more than one period's rise is a violation.
  double current_max_a = 20.0;
  /// The controller's digital platform ([platform]): computation delay, ADC, DPWM. All zero
  /// (the default) is the ideal sampled controller.
  sim::PlatformConfig platform;
};

/// `s` run on another plant: L, C, Vin (the first Vin step) and R from `p`, everything else
/// (loads, later Vin steps, topology, frequency, nominal model, PI gains) from `s`. For studies
/// over a randomized plant space; the caller keeps Vin above Vref.
Scenario with_plant(const Scenario& s, const sim::PlantParams& p);

/// `s` with the power stage's parasitics of `p` (sim::kParasitics: DCR, Ron, dead time, body
/// diode, ESR), everything else from `s`.
Scenario with_parasitics(const Scenario& s, const sim::PlantParams& p);

/// `KEY=VALUE` overrides of [plant] keys, applied before validation.
using Overrides = std::vector<std::pair<std::string, double>>;
/// Overrides from `--set KEY=VALUE` texts; throws config::ConfigError naming the bad one.
Overrides parse_overrides(const std::vector<std::string>& sets);

/// The scenario directory: $BUCKRL_DATA_DIR/scenarios if set, else the source tree's.
std::string scenario_dir();
/// Names of the scenarios in scenario_dir(), sorted.
std::vector<std::string> list_scenarios();

/// Loads `name_or_path` (a scenario name, or a path ending in .toml). Throws config::ConfigError
/// naming the file, key and reason for any unknown key, bad value or non-physical setting.
Scenario load_scenario(const std::string& name_or_path, const Overrides& overrides = {});

}  // namespace buckrl::eval
