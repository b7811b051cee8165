#include "config/run_config.hpp"

#include <cstdlib>
#include <filesystem>

#include "config/loaders.hpp"
#include "config/toml_reader.hpp"

#ifndef BUCKRL_DATA_DIR
#define BUCKRL_DATA_DIR "deploy"
#endif

namespace buckrl::config {

std::string data_dir() {
  if (const char* d = std::getenv("BUCKRL_DATA_DIR"); d && *d) return d;
  return BUCKRL_DATA_DIR;
}

std::string default_config_path() { return data_dir() + "/configs/default.toml"; }

RunConfig load_run_config(const std::string& path) {
  if (!std::filesystem::exists(path)) throw ConfigError(path + ": no such file");
  const toml::table doc = parse_file(path);
  TableReader root(doc, path, "");
  RunConfig c;
  c.file = path;
  TableReader run = root.table("run");
  const std::int64_t seed = run.integer("seed", 1);
  if (seed < 0) run.fail("seed", "must be >= 0");
  c.seed = static_cast<std::uint64_t>(seed);
  c.vref_v = run.number("vref_v", c.vref_v);
  if (!(c.vref_v > 0.0) || !std::isfinite(c.vref_v)) run.fail("vref_v", "must be > 0");
  c.p_cpl_w = run.number("p_cpl_w", c.p_cpl_w);
  if (!(c.p_cpl_w >= 0.0) || !std::isfinite(c.p_cpl_w)) run.fail("p_cpl_w", "must be >= 0");
  run.finish();
  TableReader plant = root.table("plant");
  c.plant = read_plant(plant, sim::PlantParams{});
  if (c.plant.vin_v <= c.vref_v) plant.fail("vin_v", "must exceed run.vref_v for a buck");
  TableReader randomize = root.table("randomize");
  c.randomize = read_ranges(randomize, c.plant, c.p_cpl_w);
  root.finish();
  return c;
}

}  // namespace buckrl::config
