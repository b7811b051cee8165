#include "eval/scenario.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <charconv>
#include <cstdlib>
#include <filesystem>

#include "config/loaders.hpp"
#include "config/overrides.hpp"
#include "config/paths.hpp"
#include "config/toml_reader.hpp"

namespace buckrl::eval {

namespace fs = std::filesystem;
using config::ConfigError;
using config::TableReader;

std::string scenario_dir() { return config::scenario_dir(); }

std::vector<std::string> list_scenarios() { return config::toml_names(scenario_dir()); }

namespace {

constexpr double kMaxVoltageV = 1e5;  // as plant.vin_v's range

sim::StepSchedule read_steps(TableReader& root, const char* key, const char* value_key,
                             double t_end_s, std::optional<double> initial) {
  std::vector<sim::StepSchedule::Step> steps;
  if (initial) steps.push_back({0.0, *initial});
  for (TableReader& s : root.tables(key)) {
    const double t = s.required_number("t_s");
    const double v = s.required_number(value_key);
    if (!std::isfinite(t) || t < 0.0) s.fail("t_s", "must be >= 0 and finite");
    if (t > t_end_s)
      s.fail("t_s", fmt::format("step at {} s is after the end t_end_s = {} s", t, t_end_s));
    if (!std::isfinite(v)) s.fail(value_key, "must be finite");
    s.finish();
    if (initial && t == 0.0)
      steps.front().value = v;
    else
      steps.push_back({t, v});
  }
  if (Status e = sim::StepSchedule::validate(steps); !e.ok()) root.fail(key, e.message());
  return sim::StepSchedule(std::move(steps));
}

// The [[load]] and [[vin]] steps of `s` (its plant, Vref and rating already read), each
// range-checked against the converter.
void read_events(TableReader& root, Scenario& s) {
  s.load_w = read_steps(root, "load", "p_w", s.t_end_s, std::nullopt);
  for (const auto& st : s.load_w.steps())
    if (st.value < 0.0)
      root.fail("load", fmt::format("power {} W at {} s is negative", st.value, st.t_s));
  if (s.load_w.steps().front().t_s != 0.0) root.fail("load", "the first step must be at t_s = 0");
  s.vin_v = read_steps(root, "vin", "vin_v", s.t_end_s, s.plant.vin_v);
  double vin_max_v = 0.0;
  for (const auto& st : s.vin_v.steps()) {
    if (st.value <= s.vref_v)
      root.fail("vin",
                fmt::format("Vin = {} V at {} s must exceed vref_v for a buck", st.value, st.t_s));
    if (st.value > kMaxVoltageV)
      root.fail("vin",
                fmt::format("Vin = {} V at {} s is above {} V", st.value, st.t_s, kMaxVoltageV));
    vin_max_v = std::max(vin_max_v, st.value);
  }
  // Ten times what the converter can deliver (its highest Vin at its current rating): beyond
  // that a load is a typo, not a collapse study.
  const double p_max_w = 10.0 * vin_max_v * s.current_max_a;
  for (const auto& st : s.load_w.steps())
    if (st.value > p_max_w)
      root.fail("load", fmt::format("power {} W at {} s is above 10 x Vin x current_max_a = {} W",
                                    st.value, st.t_s, p_max_w));
  if (s.nominal_p_cpl_w && !(*s.nominal_p_cpl_w >= 0.0 && *s.nominal_p_cpl_w <= p_max_w))
    root.fail("nominal.p_cpl_w", fmt::format("must be in [0, {}] W", p_max_w));
}

}  // namespace

Scenario with_parasitics(const Scenario& s, const sim::PlantParams& p) {
  Scenario out = s;
  sim::copy_parasitics(p, out.plant);
  return out;
}

Scenario with_plant(const Scenario& s, const sim::PlantParams& p) {
  Scenario out = s;
  out.plant.vin_v = p.vin_v;
  out.plant.inductance_h = p.inductance_h;
  out.plant.capacitance_f = p.capacitance_f;
  out.plant.load_resistance_ohm = p.load_resistance_ohm;
  std::vector<sim::StepSchedule::Step> vin = s.vin_v.steps();
  if (vin.empty() || vin.front().t_s != 0.0)
    vin.insert(vin.begin(), {0.0, p.vin_v});
  else
    vin.front().value = p.vin_v;
  out.vin_v = sim::StepSchedule(std::move(vin));
  return out;
}

Scenario load_scenario(const std::string& name_or_path, const Overrides& overrides) {
  const std::string path = config::scenario_path(name_or_path);
  if (path.empty() && name_or_path.ends_with(".toml"))
    throw ConfigError(fmt::format("{}: no such file", name_or_path));
  if (path.empty())
    throw ConfigError(fmt::format("unknown scenario \"{}\" (known: {})", name_or_path,
                                  fmt::join(list_scenarios(), ", ")));
  toml::table doc = config::parse_file(path);
  // Overrides go into [plant] before it is read, so they pass the same validation.
  if (!overrides.empty()) {
    if (!doc.contains("plant")) doc.insert("plant", toml::table{});
    toml::table* plant = doc["plant"].as_table();
    if (!plant) throw ConfigError(fmt::format("{}: plant: expected a table", path));
    for (const auto& [k, v] : overrides) plant->insert_or_assign(k, v);
  }

  TableReader root(doc, path, "");
  Scenario s;
  s.file = path;
  s.name = root.string("name", fs::path(path).stem().string());
  s.description = root.string("description", "");
  s.t_end_s = root.required_number("t_end_s");
  // Bounded so one scenario's trace (a point per period) stays in memory: 60 s at 2 MHz is
  // 1.2e8 periods.
  if (!(s.t_end_s > 0.0 && s.t_end_s <= 60.0))
    root.fail("t_end_s", fmt::format("must be in (0, 60] s, got {}", s.t_end_s));
  s.vref_v = root.number("vref_v", s.vref_v);
  s.current_max_a = root.number("current_max_a", s.current_max_a);
  if (!(s.current_max_a > 0.0) || !std::isfinite(s.current_max_a))
    root.fail("current_max_a", "must be > 0 (A)");
  if (!(s.vref_v > 0.0 && s.vref_v < kMaxVoltageV))
    root.fail("vref_v", fmt::format("must be in (0, {}) V", kMaxVoltageV));

  TableReader plant = root.table("plant");
  s.plant = config::read_plant(plant, sim::PlantParams{});
  if (s.plant.vin_v <= s.vref_v)
    root.fail("plant.vin_v", fmt::format("Vin = {} V must exceed vref_v = {} V for a buck",
                                         s.plant.vin_v, s.vref_v));
  if (s.plant.cpl_vmin_v >= s.vref_v) root.fail("plant.cpl_vmin_v", "must be below vref_v");
  TableReader nominal = root.table("nominal");
  if (nominal.has("p_cpl_w")) s.nominal_p_cpl_w = nominal.number("p_cpl_w", 0.0);
  s.nominal = config::read_plant(nominal, sim::PlantParams{});

  read_events(root, s);

  TableReader pi = root.table("pi");
  control::PiConfig pi_defaults;
  pi_defaults.vref_v = s.vref_v;
  pi_defaults.sample_period_s = s.plant.period_s();
  s.pi = config::read_pi(pi, pi_defaults);
  TableReader platform = root.table("platform");
  s.platform = config::read_platform(platform);
  root.finish();
  return s;
}

Overrides parse_overrides(const std::vector<std::string>& sets) {
  Overrides overrides;
  for (const auto& kv : sets) {
    std::pair<std::string, double> o;
    if (auto e = config::parse_number_override(kv, o); !e.empty())
      throw config::ConfigError(fmt::format("--set {}: {}", kv, e));
    overrides.push_back(o);
  }
  return overrides;
}

}  // namespace buckrl::eval
