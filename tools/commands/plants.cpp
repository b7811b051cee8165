// buckrl plants: draw plants from a config's randomized plant space, exactly as environment
// `--env-id` would, with the steady duty and the lumped uncertainties d1, d2 at each.
#include <fmt/format.h>

#include <cmath>
#include <memory>
#include <nlohmann/json.hpp>

#include "config/paths.hpp"
#include "config/run_config.hpp"
#include "config/toml_reader.hpp"
#include "sim/plant.hpp"
#include "sim/plant_sampler.hpp"
#include "tools/commands.hpp"
#include "util/seeds.hpp"

namespace buckrl::tools {

namespace {

struct PlantsArgs {
  std::string config;
  int count = 8;
  int env_id = 0;
  bool json = false;
};

// One draw as a JSON object or a table row: its plant, steady duty and d1, d2 at Vref.
void print_draw(const config::RunConfig& c, int i, const sim::PlantDraw& d, bool json,
                nlohmann::json& out) {
  // The nominal model's error at this plant's own steady state (vo = Vref).
  const double duty = c.vref_v / d.plant.vin_v;
  const sim::PlantState x{d.p_cpl_w / c.vref_v + c.vref_v / d.plant.load_resistance_ohm, c.vref_v,
                          false};
  const sim::Uncertainty u = sim::lumped_uncertainty(d.plant, {duty, d.plant.vin_v, d.p_cpl_w},
                                                     c.plant, {duty, c.plant.vin_v, c.p_cpl_w}, x);
  const double r = d.plant.load_resistance_ohm;
  if (json) {
    out.push_back(
        {{"inductance_h", d.plant.inductance_h},
         {"capacitance_f", d.plant.capacitance_f},
         {"vin_v", d.plant.vin_v},
         {"load_resistance_ohm", std::isfinite(r) ? nlohmann::json(r) : nlohmann::json(nullptr)},
         {"p_cpl_w", d.p_cpl_w},
         {"steady_duty", duty},
         {"d1_a_per_s", u.d1_a_per_s},
         {"d2_v_per_s", u.d2_v_per_s}});
    return;
  }
  fmt::print("{:>4} {:>8.3f} {:>8.1f} {:>7.1f} {:>8} {:>7.1f} {:>6.3f} {:>11.2f} {:>11.2f}\n", i,
             d.plant.inductance_h * 1e3, d.plant.capacitance_f * 1e6, d.plant.vin_v,
             std::isfinite(r) ? fmt::format("{:.1f}", r) : "none", d.p_cpl_w, duty,
             u.d1_a_per_s * 1e-3, u.d2_v_per_s * 1e-3);
}

int run_plants(const PlantsArgs& a) {
  const config::RunConfig c =
      config::load_run_config(a.config.empty() ? config::default_config_path() : a.config);
  if (a.count < 1) throw config::ConfigError("--count: must be >= 1");
  if (a.env_id < 0) throw config::ConfigError("--env-id: must be >= 0");
  const std::uint64_t seed = util::env_seed(c.seed, static_cast<std::uint64_t>(a.env_id));
  sim::PlantSampler sampler(c.plant, c.randomize, c.vref_v, seed);
  nlohmann::json out = nlohmann::json::array();
  if (!a.json)
    fmt::print(
        "{} (seed {} = base {} + env {})\n{:>4} {:>8} {:>8} {:>7} {:>8} {:>7} {:>6} {:>11} "
        "{:>11}\n",
        c.file, seed, c.seed, a.env_id, "draw", "L[mH]", "C[uF]", "Vin[V]", "R[ohm]", "P[W]",
        "duty", "d1[A/ms]", "d2[V/ms]");
  for (int i = 0; i < a.count; ++i) print_draw(c, i, sampler.sample(), a.json, out);
  if (a.json) fmt::print("{}\n", out.dump(2));
  return 0;
}

}  // namespace

Handler add_plants(CLI::App& pl) {
  auto a = std::make_shared<PlantsArgs>();
  pl.add_option("--config", a->config, "run configuration (default: deploy/configs/default.toml)");
  pl.add_option("-n,--count", a->count, "number of draws")->capture_default_str();
  pl.add_option("--env-id", a->env_id, "environment id (seed = run.seed + env id)")
      ->capture_default_str();
  pl.add_flag("--json", a->json, "JSON on stdout");
  return [a] { return run_plants(*a); };
}

}  // namespace buckrl::tools
