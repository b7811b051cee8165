#pragma once
/// The run configuration file (`deploy/configs/*.toml`): nominal plant, randomized plant space
/// and seeds. Validated once at load; later sections (learning, transport) extend it.

#include <cstdint>
#include <string>

#include "sim/plant.hpp"
#include "sim/plant_sampler.hpp"

namespace buckrl::config {

struct RunConfig {
  std::string file;
  std::uint64_t seed = 1;      ///< Base seed; environment i uses seed + i.
  double vref_v = 100.0;       ///< Voltage reference (V).
  double p_cpl_w = 300.0;      ///< Nominal CPL power (W).
  sim::PlantParams plant;      ///< Nominal plant (Table I by default).
  sim::PlantRanges randomize;  ///< Ranges sampled per episode.
};

/// Sections: [run] seed, vref_v, p_cpl_w; [plant]; [randomize]. Throws ConfigError naming the
/// file, key and reason for any unknown key or bad value.
RunConfig load_run_config(const std::string& path);

/// The data directory (scenarios/, configs/): $BUCKRL_DATA_DIR if set, else the source tree's
/// deploy/ folder as configured at build time.
std::string data_dir();
/// The default run configuration: data_dir()/configs/default.toml.
std::string default_config_path();

/// Seed of environment `env_id` (EnvPool convention: base seed + env id).
inline std::uint64_t env_seed(std::uint64_t base, std::uint64_t env_id) { return base + env_id; }

}  // namespace buckrl::config
