// buckrl: the user-facing command. Subcommands: eval, scenarios, plants, robustness, train,
// monitor.
#include <fmt/format.h>
#include <fmt/ranges.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <charconv>
#include <csignal>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <map>
#include <memory>

#include "codegen/c_controller.hpp"
#include "config/overrides.hpp"
#include "config/run_config.hpp"
#include "config/toml_reader.hpp"
#include "control/pi.hpp"
#include "eval/baselines.hpp"
#include "eval/compare.hpp"
#include "eval/metrics.hpp"
#include "eval/report.hpp"
#include "eval/runner.hpp"
#include "eval/scenario.hpp"
#include "eval/tuner.hpp"
#include "report/paper_report.hpp"
#include "rl/checkpoint.hpp"
#include "service/cli.hpp"
#include "service/security.hpp"
#include "sim/plant_sampler.hpp"
#include "tools/export_command.hpp"
#include "tools/launcher.hpp"
#include "tools/monitor.hpp"
#include "train/policy_io.hpp"
#include "train/trainer.hpp"
#include "transport/dds.hpp"
#include "util/seeds.hpp"

namespace {

using namespace buckrl;

constexpr int kExitUsage = 2;      // bad input of any kind
constexpr int kExitRunFailed = 3;  // a run collapsed, diverged or the solver failed

struct EvalArgs {
  std::vector<std::string> controllers;
  std::string policy;
  std::string scenario = "paper-900w";
  std::string model = "switched";
  std::string integrator = "cvode";
  std::vector<std::string> sets;
  std::string plot, csv, json_file;
  bool json = false;
  int rk4_substeps = 2;
};

std::unique_ptr<control::Controller> make_controller(const std::string& spec,
                                                     const eval::Scenario& s) {
  if (eval::is_baseline(spec)) return eval::make_baseline(spec, s);
  if (spec.starts_with("dqn:")) return train::load_policy(spec.substr(4));
  if (auto c = codegen::make_c_controller(spec)) return c;
  if (spec.starts_with("hold:")) {
    // hold:A:CHECKPOINT, the checkpoint's MDP with action A held: its carrier law alone.
    const std::string rest = spec.substr(5);
    const auto colon = rest.find(':');
    int a = -1;
    const auto [end, ec] =
        std::from_chars(rest.data(), rest.data() + std::min(colon, rest.size()), a);
    if (colon == std::string::npos || ec != std::errc() || end != rest.data() + colon || a < 0)
      throw config::ConfigError(
          fmt::format("--controller {}: expected hold:ACTION:CHECKPOINT, ACTION an index", spec));
    auto p = train::load_policy(rest.substr(colon + 1), fmt::format("hold:{}", a));
    if (a >= p->actions().size())
      throw config::ConfigError(
          fmt::format("--controller {}: the checkpoint has {} actions", spec, p->actions().size()));
    p->hold_action(a);
    return p;
  }
  if (spec.starts_with("duty:")) {
    const std::string v = spec.substr(5);
    char* end = nullptr;
    const double d = std::strtod(v.c_str(), &end);
    if (v.empty() || end != v.c_str() + v.size() || !(d >= 0.0 && d <= 1.0))
      throw config::ConfigError(
          fmt::format("--controller {}: duty must be a number in [0, 1]", spec));
    return std::make_unique<control::ConstantDuty>(d);
  }
  throw config::ConfigError(
      fmt::format("--controller {}: unknown controller (expected pi, pi-tuned, pi:FILE, smc, "
                  "duty:D, dqn:CHECKPOINT, hold:A:CHECKPOINT or c:DIR[:q15])",
                  spec));
}

int run_eval(const EvalArgs& a) {
  eval::Overrides overrides;
  for (const auto& kv : a.sets) {
    std::pair<std::string, double> o;
    if (auto e = config::parse_number_override(kv, o); !e.empty())
      throw config::ConfigError(fmt::format("--set {}: {}", kv, e));
    overrides.push_back(o);
  }
  const eval::Scenario s = eval::load_scenario(a.scenario, overrides);
  sim::SimulatorOptions opt;
  if (!sim::parse_fidelity(a.model, opt.fidelity))
    throw config::ConfigError(fmt::format("--model {}: expected switched or averaged", a.model));
  if (!sim::parse_integrator_kind(a.integrator, opt.integrator))
    throw config::ConfigError(
        fmt::format("--integrator {}: expected cvode, erk or rk4", a.integrator));
  if (a.rk4_substeps < 1) throw config::ConfigError("--rk4-substeps: must be >= 1");
  opt.integrator_options.rk4_substeps = a.rk4_substeps;

  // A policy is scored beside the PI unless controllers are named explicitly.
  std::vector<std::string> specs = a.controllers;
  if (!a.policy.empty()) specs.insert(specs.begin(), "dqn:" + a.policy);
  if (a.controllers.empty()) specs.push_back("pi");
  if (a.controllers.empty() && !a.policy.empty()) specs.push_back(eval::kStrongestBaseline);
  std::vector<std::unique_ptr<control::Controller>> controllers;
  for (const auto& c : specs) controllers.push_back(make_controller(c, s));

  std::vector<eval::Evaluated> results;
  for (auto& c : controllers) results.push_back(eval::evaluate(s, *c, opt));
  if (!a.csv.empty()) {
    for (size_t i = 0; i < results.size(); ++i) {
      std::string path = a.csv;
      if (results.size() > 1) {
        const auto dot = path.rfind(".csv");
        std::string stem = dot == std::string::npos ? path : path.substr(0, dot);
        std::string tag = results[i].run.controller;
        for (char& ch : tag)
          if (ch == ':') ch = '_';
        path = fmt::format("{}-{}.csv", stem, tag);
      }
      eval::write_trace_csv(path, results[i].run);
    }
  }
  if (!a.plot.empty()) eval::plot_runs(a.plot, s, results, {});
  const nlohmann::json j = eval::to_json(s, results);
  if (!a.json_file.empty()) {
    std::FILE* f = std::fopen(a.json_file.c_str(), "w");
    if (!f) throw std::runtime_error(fmt::format("cannot write {}", a.json_file));
    fmt::print(f, "{}\n", j.dump(2));
    std::fclose(f);
  }
  if (a.json)
    fmt::print("{}\n", j.dump(2));
  else
    fmt::print("{}{}", eval::format_table(s, results), eval::format_verdicts(results));
  for (const auto& r : results)
    if (r.run.status != eval::RunStatus::kOk) return kExitRunFailed;
  return 0;
}

struct TrainArgs {
  bool local = false;
  int actors = 2;
  service::ServiceOptions service;
  std::string config;
  std::string run_dir;
  std::vector<std::string> sets;
  std::string resume;
  bool no_eval = false;
  bool quiet = false;
  std::string actor_priority = "idle";
};

int run_train(const TrainArgs& a) {
  const std::string path = a.config.empty() ? config::default_config_path() : a.config;
  const config::RunConfig c = config::load_run_config(path, a.sets);
  std::string run_dir = a.run_dir, stamp_id;
  {
    const std::time_t now = std::time(nullptr);
    char stamp[32];
    std::strftime(stamp, sizeof stamp, "%Y%m%d-%H%M%S", std::localtime(&now));
    stamp_id = stamp;
  }
  if (run_dir.empty()) run_dir = "runs/" + stamp_id;
  if (!a.local) {
    tools::LaunchOptions lo;
    lo.service = a.service;
    lo.service.config = path;
    lo.service.sets = a.sets;
    if (lo.service.run_id.empty()) lo.service.run_id = "run-" + stamp_id;
    lo.num_actors = a.actors;
    lo.run_dir = run_dir;
    lo.evaluate = !a.no_eval;
    lo.quiet = a.quiet;
    lo.resume = a.resume;
    lo.actor_priority = a.actor_priority;
    service::install_signal_handlers();
    return tools::launch_training(lo);
  }
  service::install_signal_handlers();
  train::TrainOptions o;
  o.run_dir = run_dir;
  o.stop = &service::stop_flag();
  o.resume = a.resume;
  o.evaluate = !a.no_eval;
  o.quiet = a.quiet;
  fmt::print(stderr, "buckrl train: config {}, run folder {}\n", path, run_dir);
  const train::TrainSummary s = train::train_local(c, o);
  fmt::print(
      "trained {} env steps, {} updates in {:.1f} s ({:.0f} steps/s, {:.0f} updates/s); "
      "best checkpoint {}\n",
      s.env_steps, s.updates, s.wall_s, s.env_steps_per_s, s.updates_per_s, s.best_checkpoint);
  return 0;
}

struct RobustnessArgs {
  std::vector<std::string> controllers;
  std::string scenario = "paper-900w";
  std::string config;
  std::string space;
  std::vector<std::string> sets;
  std::string baseline{eval::kStrongestBaseline};  // scored beside the Table II PI
  int count = 32;
  int env_id = 100000;  // a plant stream apart from the training environments' 0, 1, ...
  bool json = false;
};

// "limit cycle, offset, current" flags of a run's events, for the per-plant verdict.
std::string event_flags(const eval::Metrics& m) {
  int lc = 0, off = 0, cur = 0;
  for (const auto& e : m.events) {
    lc += e.limit_cycle;
    off += e.offset;
    cur += e.current_violation;
  }
  std::string f;
  if (lc) f += " limit-cycle";
  if (off) f += " offset";
  if (cur) f += " current";
  return f;
}

// Every controller against the PI and the strongest baseline on `count` plants drawn from the
// config's [randomize] space, each run on the scenario's events: how often the verdict holds
// off the nominal plant, and where a controller limit-cycles, offsets or breaks the current
// limit.
int run_robustness(const RobustnessArgs& a) {
  if (a.controllers.empty())
    throw config::ConfigError(
        "--controller: name at least one controller to compare with the baselines");
  if (a.count < 1) throw config::ConfigError("--count: must be >= 1");
  if (a.env_id < 0) throw config::ConfigError("--env-id: must be >= 0");
  if (!a.space.empty() && !a.config.empty())
    throw config::ConfigError("--space and --config: give one of them");
  if (a.baseline == "pi" || !eval::is_baseline(a.baseline))
    throw config::ConfigError(fmt::format(
        "--baseline {}: expected a classical controller other than the Table II PI (which is "
        "always scored): smc, pi:FILE or one of {}",
        a.baseline, fmt::join(eval::named_controllers(), ", ")));
  std::string path = a.config.empty() ? config::default_config_path() : a.config;
  if (!a.space.empty()) {
    path = config::data_dir() + "/configs/" + a.space + ".toml";
    if (!std::filesystem::exists(path))
      throw config::ConfigError(
          fmt::format("--space {}: no such plant space ({} does not exist; known: default, "
                      "wide)",
                      a.space, path));
  }
  const config::RunConfig c = config::load_run_config(path, a.sets);
  const eval::Scenario base = eval::load_scenario(a.scenario);
  const std::uint64_t seed = util::env_seed(c.seed, static_cast<std::uint64_t>(a.env_id));
  sim::PlantSampler sampler(c.plant, c.randomize, c.vref_v, seed);
  std::vector<std::unique_ptr<control::Controller>> ctrls;
  for (const auto& spec : a.controllers) ctrls.push_back(make_controller(spec, base));
  const std::vector<std::string> baselines{"pi", a.baseline};
  const std::size_t n = ctrls.size(), nb = baselines.size();
  // Per controller and baseline: plants won; metrics lost (name -> plants); plants where the
  // controller limit-cycles / offsets / breaks the limit and the baseline does not.
  std::vector<std::vector<int>> beats(n, std::vector<int>(nb, 0));
  std::vector<std::vector<std::map<std::string, int>>> lost(
      n, std::vector<std::map<std::string, int>>(nb));
  std::vector<std::map<std::string, int>> faults(n);
  nlohmann::json rows = nlohmann::json::array();
  if (!a.json) {
    fmt::print("{} on {} plants from {} [randomize] (seed {} = base {} + env {})\n", base.name,
               a.count, c.file, seed, c.seed, a.env_id);
    fmt::print("{:>5} {:>7} {:>7} {:>7}", "plant", "L[mH]", "C[uF]", "Vin[V]");
    for (const auto& spec : a.controllers) fmt::print("  {:<34}", spec.substr(0, 34));
    fmt::print("\n");
  }
  for (int k = 0; k < a.count; ++k) {
    const sim::PlantDraw d = sampler.sample();
    const eval::Scenario s = eval::with_plant(base, d.plant);
    std::vector<eval::Metrics> mb;
    for (const auto& b : baselines) mb.push_back(eval::evaluate_baseline(b, s, {}).metrics);
    nlohmann::json row = {{"inductance_h", d.plant.inductance_h},
                          {"capacitance_f", d.plant.capacitance_f},
                          {"vin_v", d.plant.vin_v},
                          {"results", nlohmann::json::array()}};
    for (std::size_t j = 0; j < nb; ++j) row["baseline_flags"][baselines[j]] = event_flags(mb[j]);
    if (!a.json)
      fmt::print("{:>5} {:>7.3f} {:>7.1f} {:>7.1f}", k, d.plant.inductance_h * 1e3,
                 d.plant.capacitance_f * 1e6, d.plant.vin_v);
    for (std::size_t i = 0; i < n; ++i) {
      const eval::Metrics m = eval::evaluate(s, *ctrls[i], {}).metrics;
      nlohmann::json result = {{"controller", a.controllers[i]}, {"flags", event_flags(m)}};
      std::string cell;
      for (std::size_t j = 0; j < nb; ++j) {
        const eval::Comparison v = eval::compare_metrics(m, mb[j]);
        beats[i][j] += v.beats_on_every_metric() ? 1 : 0;
        for (const auto& mc : v.metrics)
          if (mc.outcome < 0)
            ++lost[i][j][mc.event.substr(0, mc.event.find(' ')) + " " + mc.metric];
        if (!v.complete) ++lost[i][j]["run stopped early"];
        result["versus"][baselines[j]] = eval::to_json(v);
        cell +=
            fmt::format("{}{}", j ? " " : "",
                        !v.complete ? "stop" : fmt::format("{}/{}/{}", v.wins, v.ties, v.losses));
      }
      // Faults the controller has where the strongest baseline has none.
      for (std::size_t e = 0; e < m.events.size() && e < mb[nb - 1].events.size(); ++e) {
        const auto &x = m.events[e], &y = mb[nb - 1].events[e];
        if (x.limit_cycle && !y.limit_cycle) ++faults[i]["limit cycle"];
        if (x.offset && !y.offset) ++faults[i]["offset"];
        if (x.current_violation && !y.current_violation) ++faults[i]["current limit"];
      }
      cell += event_flags(m);
      row["results"].push_back(result);
      if (!a.json) fmt::print("  {:<34}", cell);
    }
    if (!a.json) fmt::print("\n");
    rows.push_back(row);
  }
  nlohmann::json summary = nlohmann::json::array();
  for (std::size_t i = 0; i < n; ++i) {
    nlohmann::json per = nlohmann::json::object();
    for (std::size_t j = 0; j < nb; ++j) {
      std::string worst;
      for (const auto& [metric, count] : lost[i][j])
        worst += fmt::format("{}{} ({})", worst.empty() ? "" : ", ", metric, count);
      per[baselines[j]] = {{"beats_on_every_metric", beats[i][j]}, {"lost", lost[i][j]}};
      if (!a.json && a.controllers[i] != baselines[j])
        fmt::print("{}: beats the {} on every metric on {} of {} plants{}{}\n", a.controllers[i],
                   eval::baseline_label(baselines[j]), beats[i][j], a.count,
                   worst.empty() ? "" : "; lost: ", worst);
    }
    std::string f;
    for (const auto& [what, count] : faults[i])
      f += fmt::format("{}{} on {} events", f.empty() ? "" : ", ", what, count);
    if (!a.json && !f.empty())
      fmt::print("{}: where the {} has none: {}\n", a.controllers[i], a.baseline, f);
    summary.push_back({{"controller", a.controllers[i]},
                       {"plants", a.count},
                       {"versus", per},
                       {"faults_beyond_strongest", faults[i]}});
  }
  if (!a.json)
    fmt::print(
        "cells: better/tied/worse against {} then {}; flags name events that limit-cycle "
        "(ripple > {:g} x the PWM floor), offset (> {:g} V) or break the current limit\n",
        baselines[0], baselines[1], eval::kLimitCycleRatio, eval::kOffsetV);
  if (a.json)
    fmt::print("{}\n", nlohmann::json{{"scenario", base.name},
                                      {"config", c.file},
                                      {"seed", seed},
                                      {"baselines", baselines},
                                      {"plants", rows},
                                      {"summary", summary}}
                           .dump(2));
  return 0;
}

struct TuneArgs {
  std::string config;
  std::string start = "pi";
  std::string out;
  std::string name = "pi-tuned";
  int plants = 6;
  int env_id = 200000;  // apart from the training environments and from `robustness`
  int grid = 3;
  int budget = 600;
  bool quiet = false;
};

// The tuning cases: the paper's three scenarios on the nominal plant, then paper-900w's events
// on `plants` plants drawn from the config's [randomize] space.
int run_tune(const TuneArgs& a) {
  if (a.plants < 0) throw config::ConfigError("--plants: must be >= 0");
  if (a.env_id < 0) throw config::ConfigError("--env-id: must be >= 0");
  if (a.out.empty()) throw config::ConfigError("--out: name the controller file to write");
  eval::TuneOptions o;
  o.grid = a.grid;
  o.budget = a.budget;
  o.sim.integrator = sim::IntegratorKind::kRk4;  // held against CVODE by the integrator tests
  if (auto e = eval::validate(o); !e.empty()) throw config::ConfigError("tune: " + e);
  const std::string config_path = a.config.empty() ? config::default_config_path() : a.config;
  const std::string config_shown = a.config.empty() ? "deploy/configs/default.toml" : a.config;
  const config::RunConfig c = config::load_run_config(config_path);
  std::vector<eval::Scenario> cases;
  for (const std::string& n : train::paper_scenarios()) cases.push_back(eval::load_scenario(n));
  const std::uint64_t seed = util::env_seed(c.seed, static_cast<std::uint64_t>(a.env_id));
  sim::PlantSampler sampler(c.plant, c.randomize, c.vref_v, seed);
  // The corners of (L, Vin) at both ends of C: the current loop's gain is largest at low L
  // and high Vin, the voltage loop's damping lowest at low C; a random draw rarely hits them.
  const sim::PlantRanges& space = c.randomize;
  for (double l : {space.inductance_h.lo, space.inductance_h.hi})
    for (double vin : {space.vin_v.hi, space.vin_v.lo})
      for (double cap : {space.capacitance_f.lo, space.capacitance_f.hi}) {
        if (space.inductance_h.fixed() && l != space.inductance_h.lo) continue;
        if (space.vin_v.fixed() && vin != space.vin_v.lo) continue;
        if (space.capacitance_f.fixed() && cap != space.capacitance_f.lo) continue;
        sim::PlantParams p = c.plant;
        p.inductance_h = l;
        p.vin_v = vin;
        p.capacitance_f = cap;
        eval::Scenario s = eval::with_plant(cases[2], p);
        s.name = fmt::format("paper-900w corner L {:g} mH Vin {:g} V C {:g} uF", l * 1e3, vin,
                             cap * 1e6);
        cases.push_back(std::move(s));
      }
  const std::size_t corners = cases.size() - 3;
  for (int k = 0; k < a.plants; ++k) {
    eval::Scenario s = eval::with_plant(cases[2], sampler.sample().plant);
    s.name = fmt::format("paper-900w plant {}", k);
    cases.push_back(std::move(s));
  }
  control::PiConfig start = cases[0].pi;
  if (a.start != "pi") {
    if (!a.start.starts_with("pi:"))
      throw config::ConfigError(fmt::format("--start {}: expected pi or pi:FILE", a.start));
    start = eval::load_controller_file(a.start.substr(3), cases[0]).pi;
  }
  fmt::print(stderr,
             "buckrl tune: {} cases (3 paper scenarios, {} corners and {} random plants of {}, "
             "seed {}), grid {}^4, budget {}\n",
             cases.size(), corners, a.plants, config_path, seed, a.grid, a.budget);
  o.progress = [&](const eval::TuneProgress& p) {
    if (a.quiet || (p.evaluation % 10 != 0 && p.evaluation != p.budget)) return;
    fmt::print(stderr,
               "  {:>4}/{} {:<11} best {:9.2f}  kvp {:.4g} kvi {:.4g} kcp {:.4g} kci {:.4g}\n",
               p.evaluation, p.budget, p.phase, p.best_cost, p.best.kvp, p.best.kvi, p.best.kcp,
               p.best.kci);
  };
  const eval::TuneResult r = eval::tune_pi(start, cases, o);
  if (!r.found_feasible) {
    fmt::print(stderr,
               "buckrl tune: no feasible gains in {} evaluations (every point limit-cycled, "
               "offset, broke the current limit or collapsed); nothing written\n",
               r.evaluations);
    return 1;
  }
  eval::ControllerFile f;
  f.name = a.name;
  f.description = fmt::format(
      "double-loop PI tuned by buckrl tune on {} (3 paper scenarios, {} corners, {} plants, "
      "seed {})",
      std::filesystem::path(config_path).filename().string(), corners, a.plants, seed);
  f.pi = r.best;
  eval::write_controller_file(
      a.out, f,
      {fmt::format("buckrl tune --config {} --plants {} --env-id {} --grid {} --budget {}",
                   config_shown, a.plants, a.env_id, a.grid, a.budget),
       fmt::format("objective {:.2f} (start {:.2f}{}), {} evaluations", r.cost.cost,
                   r.start_cost.cost, r.start_cost.feasible() ? "" : ", infeasible",
                   r.evaluations)});
  fmt::print(
      "tuned: kvp {:.4g} kvi {:.4g} kcp {:.4g} kci {:.4g}; objective {:.2f} (start {:.2f}); "
      "written to {}\n",
      r.best.kvp, r.best.kvi, r.best.kcp, r.best.kci, r.cost.cost, r.start_cost.cost, a.out);
  // Scored with the reference integrator against the start point.
  for (int k = 0; k < 3; ++k) {
    control::DoubleLoopPi tuned(r.best, a.name), from(start, "start");
    const eval::Metrics mt = eval::evaluate(cases[k], tuned, {}).metrics;
    const eval::Metrics ms = eval::evaluate(cases[k], from, {}).metrics;
    fmt::print("  {}: {}\n", cases[k].name, eval::compare_metrics(mt, ms).summary("start"));
  }
  return 0;
}

struct PlantsArgs {
  std::string config;
  int count = 8;
  int env_id = 0;
  bool json = false;
};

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
  for (int i = 0; i < a.count; ++i) {
    const sim::PlantDraw d = sampler.sample();
    // The nominal model's error at this plant's own steady state (vo = Vref).
    const double duty = c.vref_v / d.plant.vin_v;
    const sim::PlantState x{d.p_cpl_w / c.vref_v + c.vref_v / d.plant.load_resistance_ohm, c.vref_v,
                            false};
    const sim::Uncertainty u = sim::lumped_uncertainty(
        d.plant, {duty, d.plant.vin_v, d.p_cpl_w}, c.plant, {duty, c.plant.vin_v, c.p_cpl_w}, x);
    const double r = d.plant.load_resistance_ohm;
    if (a.json) {
      out.push_back(
          {{"inductance_h", d.plant.inductance_h},
           {"capacitance_f", d.plant.capacitance_f},
           {"vin_v", d.plant.vin_v},
           {"load_resistance_ohm", std::isfinite(r) ? nlohmann::json(r) : nlohmann::json(nullptr)},
           {"p_cpl_w", d.p_cpl_w},
           {"steady_duty", duty},
           {"d1_a_per_s", u.d1_a_per_s},
           {"d2_v_per_s", u.d2_v_per_s}});
    } else {
      fmt::print("{:>4} {:>8.3f} {:>8.1f} {:>7.1f} {:>8} {:>7.1f} {:>6.3f} {:>11.2f} {:>11.2f}\n",
                 i, d.plant.inductance_h * 1e3, d.plant.capacitance_f * 1e6, d.plant.vin_v,
                 std::isfinite(r) ? fmt::format("{:.1f}", r) : "none", d.p_cpl_w, duty,
                 u.d1_a_per_s * 1e-3, u.d2_v_per_s * 1e-3);
    }
  }
  if (a.json) fmt::print("{}\n", out.dump(2));
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"buckrl: learned voltage controllers for buck converters with constant power loads"};
  app.require_subcommand(1);
  app.set_help_all_flag("--help-all", "help for every subcommand");

  EvalArgs ea;
  CLI::App* ev =
      app.add_subcommand("eval", "score controllers on a scenario (metrics, bound ratios, plots)");
  ev->add_option(
      "-c,--controller", ea.controllers,
      "pi | duty:D | dqn:CHECKPOINT | hold:A:CHECKPOINT (action A held: its law alone); repeat "
      "to overlay; default pi");
  ev->add_option("--policy", ea.policy, "a trained policy checkpoint, scored beside the PI");
  ev->add_option("-s,--scenario", ea.scenario, "scenario name or path to a .toml file")
      ->capture_default_str();
  ev->add_option("--model", ea.model, "switched | averaged")->capture_default_str();
  ev->add_option("--integrator", ea.integrator, "cvode | erk | rk4")->capture_default_str();
  ev->add_option("--rk4-substeps", ea.rk4_substeps, "RK4 steps per segment")->capture_default_str();
  ev->add_option("--set", ea.sets, "override a [plant] key, e.g. --set inductance_h=1e-3");
  ev->add_option("--plot", ea.plot, "write a plot (.png or .svg)");
  ev->add_option("--csv", ea.csv, "write the trace as CSV (one file per controller)");
  ev->add_option("--json-file", ea.json_file, "write the JSON report to a file");
  ev->add_flag("--json", ea.json, "print the JSON report on stdout instead of the table");

  CLI::App* sc = app.add_subcommand("scenarios", "list the scenarios");
  PlantsArgs pa;
  CLI::App* pl = app.add_subcommand("plants", "draw plants from a config's randomized plant space");
  pl->add_option("--config", pa.config, "run configuration (default: deploy/configs/default.toml)");
  pl->add_option("-n,--count", pa.count, "number of draws")->capture_default_str();
  pl->add_option("--env-id", pa.env_id, "environment id (seed = run.seed + env id)")
      ->capture_default_str();
  pl->add_flag("--json", pa.json, "JSON on stdout");

  RobustnessArgs ra;
  CLI::App* rb = app.add_subcommand(
      "robustness",
      "every controller against the PI and the strongest baseline on plants of a plant space");
  rb->add_option("-c,--controller", ra.controllers,
                 "dqn:CHECKPOINT | hold:A:CHECKPOINT | duty:D | pi")
      ->required();
  rb->add_option("-s,--scenario", ra.scenario, "scenario whose events each plant runs")
      ->capture_default_str();
  rb->add_option(
      "--config", ra.config,
      "the plant space: its [plant] and [randomize] (default: deploy/configs/default.toml)");
  rb->add_option("--space", ra.space,
                 "a named plant space: default or wide (deploy/configs/NAME.toml)");
  rb->add_option("--set", ra.sets,
                 "override a config key of the plant space, e.g. --set randomize.vin_v=[150,250]");
  rb->add_option("-n,--count", ra.count, "number of plants")->capture_default_str();
  rb->add_option("--env-id", ra.env_id, "plant stream: seed = run.seed + env id")
      ->capture_default_str();
  rb->add_option("--baseline", ra.baseline,
                 "the strongest baseline for this plant space, scored beside the Table II PI: "
                 "a shipped controller (pi-tuned, pi-tuned-wide), pi:FILE or smc")
      ->capture_default_str();
  rb->add_flag("--json", ra.json, "JSON on stdout");

  TuneArgs ua;
  CLI::App* tu = app.add_subcommand(
      "tune", "search the double-loop PI's gains on the paper scenarios and a plant space");
  tu->add_option("--config", ua.config,
                 "the plant space: its [randomize] (default: deploy/configs/default.toml)");
  tu->add_option("--start", ua.start, "start point: pi (Table II) or pi:FILE")
      ->capture_default_str();
  tu->add_option("-o,--out", ua.out, "controller file to write (load it with -c pi:FILE)")
      ->required();
  tu->add_option("--name", ua.name, "controller name in the file")->capture_default_str();
  tu->add_option("-n,--plants", ua.plants, "plants drawn from the plant space")
      ->capture_default_str();
  tu->add_option("--env-id", ua.env_id, "plant stream: seed = run.seed + env id")
      ->capture_default_str();
  tu->add_option("--grid", ua.grid, "coarse grid values per gain")->capture_default_str();
  tu->add_option("--budget", ua.budget, "objective evaluations in all (grid included)")
      ->capture_default_str();
  tu->add_flag("-q,--quiet", ua.quiet, "no progress lines");

  tools::MonitorOptions mo;
  CLI::App* mon = app.add_subcommand(
      "monitor", "watch a running run: topics | echo TOPIC | hz TOPIC | stats | health");
  mon->add_option("command", mo.command,
                  "topics, echo, hz, stats, or health (exit 0 once the learner ingests: a "
                  "container healthcheck)")
      ->required();
  mon->add_option("topic", mo.topic,
                  "for echo and hz: weights, transitions, actor_stats, learner_stats, eval, join, "
                  "assignment");
  mon->add_option("--run-id", mo.service.run_id, "the run to attach to")->required();
  service::add_network_options(*mon, mo.service,
                               "DDS Security keystore (its monitor role: reads only)");
  mon->add_option("--duration", mo.duration_s,
                  "stop after this many seconds (topics: discovery time, default 2; health: "
                  "wait at most, default 10)")
      ->check(service::finite_in(0, 1e7));
  mon->add_option("-n,--count", mo.count, "echo: stop after this many samples")
      ->check(CLI::NonNegativeNumber);
  mon->add_flag("--full", mo.full, "echo: whole arrays instead of summaries");
  mon->add_flag("--json", mo.json, "topics: JSON");

  std::string sec_what, sec_dir;
  int sec_days = 365;
  CLI::App* se = app.add_subcommand(
      "security", "init DIR: a DDS Security keystore (CAs, role certificates, signed permissions)");
  se->add_option("what", sec_what, "init")->required()->check(CLI::IsMember({"init"}));
  se->add_option("dir", sec_dir, "the keystore folder (new)")->required();
  se->add_option("--days", sec_days, "certificate validity")
      ->capture_default_str()
      ->check(CLI::Range(1, 36500));
  bool sec_if_missing = false;
  se->add_flag("--if-missing", sec_if_missing,
               "keep a keystore already there (checked for every role) instead of refusing");

  std::string cfg_what, cfg_path;
  std::vector<std::string> cfg_sets;
  CLI::App* cf = app.add_subcommand(
      "config", "keys: every run-config key with its unit and range | show: a config resolved");
  cf->add_option("what", cfg_what, "keys or show")
      ->required()
      ->check(CLI::IsMember({"keys", "show"}));
  cf->add_option("--config", cfg_path, "show: the config (default: deploy/configs/default.toml)");
  cf->add_option("--set", cfg_sets, "show: override a key, e.g. --set dqn.lr=1e-4");

  tools::ExportArgs xa;
  CLI::App* xp = app.add_subcommand(
      "export", "a trained policy as C99 for a microcontroller (float32 and Q15), checked in C");
  xp->add_option("--policy", xa.policy, "checkpoint to export")->required();
  xp->add_option("-o,--out", xa.out, "output folder")->required();
  xp->add_flag("!--no-verify", xa.verify,
               "skip compiling both variants and checking them on the paper scenarios");

  report::ReportOptions ro;
  std::vector<std::string> report_runs;
  CLI::App* rp = app.add_subcommand(
      "report", "the paper's evaluation reproduced: one HTML page with its figures, trained here");
  rp->add_option("-o,--out", ro.out_dir, "output folder (report.html and its PNG files)")
      ->required();
  rp->add_option("--runs", report_runs,
                 "NAME=DIR: take an existing run folder instead of training it (names: default, "
                 "m8-n16, m16-n32, a1e-3-b1e-4)");
  rp->add_option("--steps", ro.steps, "env steps of each run trained here")->capture_default_str();
  rp->add_option("--grid", ro.grid, "heat-map cells per axis")->capture_default_str();
  rp->add_flag("-q,--quiet", ro.quiet, "no progress lines");

  TrainArgs ta;
  CLI::App* tr = app.add_subcommand("train", "train a DQN controller and score it against the PI");
  tr->add_flag("--local", ta.local,
               "simulator and learner in one process (default: learner + actors over DDS)");
  tr->add_option("--actors", ta.actors, "actor processes")->capture_default_str();
  ta.service.run_id.clear();
  tr->add_option("--run-id", ta.service.run_id, "run id (default: run-DATE-TIME)");
  service::add_network_options(*tr, ta.service,
                               "DDS Security keystore for the learner, the actors and the display");
  tr->add_option("--config", ta.config, "run configuration (default: deploy/configs/default.toml)");
  tr->add_option("--run-dir", ta.run_dir, "output folder (default: runs/DATE-TIME)");
  tr->add_option(
      "--set", ta.sets,
      "override a config key, e.g. --set dqn.lr=1e-4 --set train.total_env_steps=100000");
  tr->add_option("--resume", ta.resume, "resume from a checkpoint");
  tr->add_flag("--no-eval", ta.no_eval, "skip the final evaluation against the PI");
  tr->add_option("--actor-priority", ta.actor_priority,
                 "the actors' CPU priority: idle (only CPU nobody else wants: on a busy host "
                 "they stall), low (nice 10) or normal")
      ->capture_default_str()
      ->check(CLI::IsMember({"idle", "low", "normal"}));
  tr->add_flag("-q,--quiet", ta.quiet, "no progress lines");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : kExitUsage;
  }
  try {
    if (*ev) return run_eval(ea);
    if (*pl) return run_plants(pa);
    if (*rb) return run_robustness(ra);
    if (*tu) return run_tune(ua);
    if (*sc) {
      fmt::print("scenarios in {}:\n", eval::scenario_dir());
      for (const auto& n : eval::list_scenarios()) {
        const eval::Scenario s = eval::load_scenario(n);
        fmt::print("  {:<22} {}\n", n, s.description);
      }
      return 0;
    }
    if (*tr) return run_train(ta);
    if (*xp) return tools::run_export(xa);
    if (*rp) {
      for (const auto& kv : report_runs) {
        const auto eq = kv.find('=');
        if (eq == std::string::npos || eq == 0 || eq + 1 == kv.size())
          throw config::ConfigError(fmt::format("--runs {}: expected NAME=DIR", kv));
        ro.runs[kv.substr(0, eq)] = kv.substr(eq + 1);
      }
      // As `buckrl train` trains: a learner and two actors over DDS on this host.
      ro.train = [&](const report::RunSpec& spec, const std::string& config_path,
                     const std::string& dir, std::uint64_t steps) {
        tools::LaunchOptions lo;
        lo.service.run_id = fmt::format("report-{}-{}", spec.name, ::getpid());
        lo.service.config = config_path;
        lo.service.sets = spec.sets;
        lo.service.sets.push_back(fmt::format("train.total_env_steps={}", steps));
        lo.run_dir = dir;
        lo.evaluate = false;
        lo.quiet = ro.quiet;
        if (const int rc = tools::launch_training(lo); rc != 0)
          throw std::runtime_error(
              fmt::format("report: training {} ended with {} (logs in {})", spec.name, rc, dir));
      };
      const report::ReportSummary r = report::write_report(ro);
      fmt::print("{}: {} of {} of the paper's claims reproduced, {:.0f} s\n", r.html, r.claims_held,
                 r.claims, r.wall_s);
      return 0;
    }
    if (*se) {
      if (!service::init_keystore(sec_dir, sec_days, sec_if_missing)) {
        fmt::print("keystore in {} kept: it checks for every role\n", sec_dir);
        return 0;
      }
      fmt::print("keystore in {}: identity and permissions CAs, roles {}; pass --security {}\n",
                 sec_dir, "learner, actor, monitor", sec_dir);
      return 0;
    }
    if (*cf) {
      if (cfg_what == "keys") {
        fmt::print("{}", config::key_reference());
        return 0;
      }
      const config::RunConfig c = config::load_run_config(cfg_path, cfg_sets);
      fmt::print("{}# mdp fingerprint {:016x}\n", config::to_toml(c), config::mdp_fingerprint(c));
      return 0;
    }
    if (*mon) {
      service::install_signal_handlers();
      return tools::run_monitor(mo);
    }
  } catch (const config::ConfigError& e) {
    fmt::print(stderr, "buckrl: {}\n", e.what());
    return kExitUsage;
  } catch (const transport::DdsError& e) {
    fmt::print(stderr, "buckrl: {}\n", e.what());
    return 1;
  } catch (const rl::CheckpointError& e) {
    fmt::print(stderr, "buckrl: {}\n", e.what());
    return kExitUsage;
  } catch (const std::exception& e) {
    fmt::print(stderr, "buckrl: error: {}\n", e.what());
    return 1;
  }
  return 0;
}
