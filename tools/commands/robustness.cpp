// buckrl robustness: every controller against the Table II PI and the strongest baseline on
// plants drawn from a plant space, each running a scenario's events. Three steps: draw a plant,
// score every controller on it against both baselines (the per-plant row), summarize.
#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <filesystem>
#include <map>
#include <memory>

#include "config/paths.hpp"
#include "config/run_config.hpp"
#include "config/toml_reader.hpp"
#include "controllers/registry.hpp"
#include "eval/baselines.hpp"
#include "eval/compare.hpp"
#include "eval/metrics.hpp"
#include "eval/report.hpp"
#include "eval/runner.hpp"
#include "sim/plant_sampler.hpp"
#include "tools/commands.hpp"
#include "train/selector.hpp"
#include "util/seeds.hpp"

namespace buckrl::tools {

namespace {

struct RobustnessArgs {
  std::vector<std::string> controllers;
  std::string scenario = "paper-900w";
  std::string config;
  std::string space;
  std::vector<std::string> sets;
  std::string baseline{eval::kStrongestBaseline};  // scored beside the Table II PI
  int count = 32;
  int env_id = 100000;  // a plant stream apart from the training environments' 0, 1, ...
  int noise_seeds = 1;  // noise streams per plant (eval --noise-seeds)
  bool json = false;
};

// One controller on one plant: its metrics on each noise stream (eval::with_noise_seed k).
using Runs = std::vector<eval::Metrics>;

// What one controller did over the plants, against each baseline.
struct Tally {
  std::vector<int> beats;                        // plants won on every metric
  std::vector<std::map<std::string, int>> lost;  // metric -> plants where it was lost
  std::map<std::string, int> faults;             // events faulty where the strongest is not
};

// Per event, whether it limit-cycles, offsets or breaks the current limit on all but a quarter
// of the noise streams (eval::seed_quorum; on the one stream when there is one).
struct EventFaults {
  std::vector<bool> limit_cycle, offset, current;
};
EventFaults faults_of(const Runs& r) {
  EventFaults f;
  const int quorum = eval::seed_quorum(static_cast<int>(r.size()));
  for (std::size_t e = 0; e < r.front().events.size(); ++e) {
    int lc = 0, off = 0, cur = 0;
    for (const eval::Metrics& m : r) {
      if (e >= m.events.size()) continue;
      lc += m.events[e].limit_cycle;
      off += m.events[e].offset;
      cur += m.events[e].current_violation;
    }
    f.limit_cycle.push_back(lc >= quorum);
    f.offset.push_back(off >= quorum);
    f.current.push_back(cur >= quorum);
  }
  return f;
}

// "limit cycle, offset, current" flags of a controller's events, for the per-plant verdict.
std::string event_flags(const Runs& r) {
  const EventFaults f = faults_of(r);
  auto any = [](const std::vector<bool>& v) {
    return std::find(v.begin(), v.end(), true) != v.end();
  };
  std::string out;
  if (any(f.limit_cycle)) out += " limit-cycle";
  if (any(f.offset)) out += " offset";
  if (any(f.current)) out += " current";
  return out;
}

void check(const RobustnessArgs& a) {
  if (a.controllers.empty())
    throw config::ConfigError(
        "--controller: name at least one controller to compare with the baselines");
  if (a.count < 1) throw config::ConfigError("--count: must be >= 1");
  if (a.env_id < 0) throw config::ConfigError("--env-id: must be >= 0");
  if (a.noise_seeds < 1 || a.noise_seeds > 64)
    throw config::ConfigError(fmt::format("--noise-seeds {}: must be in [1, 64]", a.noise_seeds));
  if (!a.space.empty() && !a.config.empty())
    throw config::ConfigError("--space and --config: give one of them");
  if (a.baseline == "pi" || !eval::is_baseline(a.baseline))
    throw config::ConfigError(fmt::format(
        "--baseline {}: expected a classical controller other than the Table II PI (which is "
        "always scored): smc, pi:FILE or one of {}",
        a.baseline, fmt::join(eval::named_controllers(), ", ")));
}

// The plant space's config file: --config, --space NAME, or the default.
std::string space_path(const RobustnessArgs& a) {
  if (a.space.empty()) return a.config.empty() ? config::default_config_path() : a.config;
  const std::string path = config::data_dir() + "/configs/" + a.space + ".toml";
  if (!std::filesystem::exists(path))
    throw config::ConfigError(
        fmt::format("--space {}: no such plant space ({} does not exist; known: default, wide)",
                    a.space, path));
  return path;
}

// Scores controller runs `m` against each baseline's `mb` into `t`, returning the text cell.
std::string score(const Runs& m, const std::vector<Runs>& mb,
                  const std::vector<std::string>& baselines, Tally& t, nlohmann::json& result) {
  std::string cell;
  for (std::size_t j = 0; j < mb.size(); ++j) {
    const eval::Comparison v = eval::compare_over_seeds(m, mb[j]);
    t.beats[j] += v.beats_on_every_metric() ? 1 : 0;
    for (const auto& mc : v.metrics)
      if (mc.outcome < 0) ++t.lost[j][mc.event.substr(0, mc.event.find(' ')) + " " + mc.metric];
    if (!v.complete) ++t.lost[j]["run stopped early"];
    result["versus"][baselines[j]] = eval::to_json(v);
    cell += fmt::format("{}{}", j ? " " : "",
                        !v.complete ? "stop" : fmt::format("{}/{}/{}", v.wins, v.ties, v.losses));
  }
  // Faults the controller has where the strongest baseline has none.
  const EventFaults x = faults_of(m), y = faults_of(mb.back());
  for (std::size_t e = 0; e < x.offset.size() && e < y.offset.size(); ++e) {
    if (x.limit_cycle[e] && !y.limit_cycle[e]) ++t.faults["limit cycle"];
    if (x.offset[e] && !y.offset[e]) ++t.faults["offset"];
    if (x.current[e] && !y.current[e]) ++t.faults["current limit"];
  }
  return cell + event_flags(m);
}

// One plant: the baselines, then every controller against them; the JSON row.
nlohmann::json run_plant(int k, const eval::Scenario& s, const sim::PlantDraw& d,
                         const RobustnessArgs& a, const std::vector<std::string>& baselines,
                         std::vector<std::unique_ptr<control::Controller>>& ctrls,
                         std::vector<Tally>& tallies) {
  std::vector<eval::Scenario> streams;
  for (int n = 0; n < a.noise_seeds; ++n) streams.push_back(eval::with_noise_seed(s, n));
  std::vector<Runs> mb;
  for (const auto& b : baselines) {
    mb.emplace_back();
    for (const auto& sn : streams) mb.back().push_back(eval::evaluate_baseline(b, sn, {}).metrics);
  }
  nlohmann::json row = {{"inductance_h", d.plant.inductance_h},
                        {"capacitance_f", d.plant.capacitance_f},
                        {"vin_v", d.plant.vin_v},
                        {"results", nlohmann::json::array()}};
  for (std::size_t j = 0; j < baselines.size(); ++j)
    row["baseline_flags"][baselines[j]] = event_flags(mb[j]);
  if (!a.json)
    fmt::print("{:>5} {:>7.3f} {:>7.1f} {:>7.1f}", k, d.plant.inductance_h * 1e3,
               d.plant.capacitance_f * 1e6, d.plant.vin_v);
  for (std::size_t i = 0; i < ctrls.size(); ++i) {
    Runs m;
    for (const auto& sn : streams) m.push_back(eval::evaluate(sn, *ctrls[i], {}).metrics);
    nlohmann::json result = {{"controller", a.controllers[i]}, {"flags", event_flags(m)}};
    const std::string cell = score(m, mb, baselines, tallies[i], result);
    row["results"].push_back(result);
    if (!a.json) fmt::print("  {:<34}", cell);
  }
  if (!a.json) fmt::print("\n");
  return row;
}

// The summary per controller: plants won against each baseline, metrics lost, faults.
nlohmann::json summarize(const RobustnessArgs& a, const std::vector<std::string>& baselines,
                         const std::vector<Tally>& tallies) {
  nlohmann::json summary = nlohmann::json::array();
  for (std::size_t i = 0; i < tallies.size(); ++i) {
    const Tally& t = tallies[i];
    nlohmann::json per = nlohmann::json::object();
    for (std::size_t j = 0; j < baselines.size(); ++j) {
      std::string worst;
      for (const auto& [metric, count] : t.lost[j])
        worst += fmt::format("{}{} ({})", worst.empty() ? "" : ", ", metric, count);
      per[baselines[j]] = {{"beats_on_every_metric", t.beats[j]}, {"lost", t.lost[j]}};
      if (!a.json && a.controllers[i] != baselines[j])
        fmt::print("{}: beats the {} on every metric on {} of {} plants{}{}\n", a.controllers[i],
                   eval::baseline_label(baselines[j]), t.beats[j], a.count,
                   worst.empty() ? "" : "; lost: ", worst);
    }
    std::string f;
    for (const auto& [what, count] : t.faults)
      f += fmt::format("{}{} on {} events", f.empty() ? "" : ", ", what, count);
    if (!a.json && !f.empty())
      fmt::print("{}: where the {} has none: {}\n", a.controllers[i], a.baseline, f);
    summary.push_back({{"controller", a.controllers[i]},
                       {"plants", a.count},
                       {"versus", per},
                       {"faults_beyond_strongest", t.faults}});
  }
  return summary;
}

int run_robustness(const RobustnessArgs& a) {
  check(a);
  const config::RunConfig c = config::load_run_config(space_path(a), a.sets);
  const eval::Scenario base = eval::load_scenario(a.scenario);
  const std::uint64_t seed = util::env_seed(c.seed, static_cast<std::uint64_t>(a.env_id));
  sim::PlantSampler sampler(c.plant, c.randomize, c.vref_v, seed, c.platform);
  std::vector<std::unique_ptr<control::Controller>> ctrls;
  for (const auto& spec : a.controllers) ctrls.push_back(controllers::make_controller(spec, base));
  const std::vector<std::string> baselines{"pi", a.baseline};
  std::vector<Tally> tallies(ctrls.size(),
                             Tally{std::vector<int>(baselines.size(), 0),
                                   std::vector<std::map<std::string, int>>(baselines.size()),
                                   {}});
  if (!a.json) {
    fmt::print("{} on {} plants from {} [randomize] (seed {} = base {} + env {})\n", base.name,
               a.count, c.file, seed, c.seed, a.env_id);
    fmt::print("{:>5} {:>7} {:>7} {:>7}", "plant", "L[mH]", "C[uF]", "Vin[V]");
    for (const auto& spec : a.controllers) fmt::print("  {:<34}", spec.substr(0, 34));
    fmt::print("\n");
  }
  nlohmann::json rows = nlohmann::json::array();
  for (int k = 0; k < a.count; ++k) {
    const sim::PlantDraw d = sampler.sample();
    // A space that models no parasitics or platform keeps the scenario's: mcu-900w stays on
    // its MCU.
    const eval::Scenario s =
        train::with_run_effects(eval::with_plant(base, d.plant), c, d.plant, d.platform);
    rows.push_back(run_plant(k, s, d, a, baselines, ctrls, tallies));
  }
  const nlohmann::json summary = summarize(a, baselines, tallies);
  if (a.json)
    fmt::print("{}\n", nlohmann::json{{"scenario", base.name},
                                      {"config", c.file},
                                      {"seed", seed},
                                      {"baselines", baselines},
                                      {"plants", rows},
                                      {"summary", summary}}
                           .dump(2));
  else
    fmt::print(
        "cells: better/tied/worse against {} then {}; flags name events that limit-cycle "
        "(ripple > {:g} x the PWM and sensor-noise floors), offset (> {:g} V beyond the "
        "sensor's error) or break the current limit\n",
        baselines[0], baselines[1], eval::kLimitCycleRatio, eval::kOffsetV);
  return 0;
}

}  // namespace

Handler add_robustness(CLI::App& rb) {
  auto a = std::make_shared<RobustnessArgs>();
  rb.add_option("-c,--controller", a->controllers,
                "dqn:CHECKPOINT | hold:A:CHECKPOINT | duty:D | pi")
      ->required();
  rb.add_option("-s,--scenario", a->scenario, "scenario whose events each plant runs")
      ->capture_default_str();
  rb.add_option(
      "--config", a->config,
      "the plant space: its [plant] and [randomize] (default: deploy/configs/default.toml)");
  rb.add_option("--space", a->space,
                "a named plant space: default, wide or mcu (deploy/configs/NAME.toml)");
  rb.add_option("--set", a->sets,
                "override a config key of the plant space, e.g. --set randomize.vin_v=[150,250]");
  rb.add_option("-n,--count", a->count, "number of plants")->capture_default_str();
  rb.add_option("--env-id", a->env_id, "plant stream: seed = run.seed + env id")
      ->capture_default_str();
  rb.add_option("--baseline", a->baseline,
                "the strongest baseline for this plant space, scored beside the Table II PI: "
                "a shipped controller (pi-tuned, pi-tuned-wide, pi-tuned-mcu, toc, toc-margin, "
                "toc-identify, toc-mcu), "
                "pi:FILE or smc")
      ->capture_default_str();
  rb.add_option("--noise-seeds", a->noise_seeds,
                "noise streams per plant, paired as in eval --noise-seeds (a metric or a flag "
                "counts where all but a quarter of them agree)")
      ->capture_default_str();
  rb.add_flag("--json", a->json, "JSON on stdout");
  return [a] { return run_robustness(*a); };
}

}  // namespace buckrl::tools
