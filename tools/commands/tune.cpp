// buckrl tune: the double-loop PI's gains searched on the paper scenarios, the plant space's
// corners and plants drawn from it (eval::tuning_cases, eval::tune_pi), written as a
// controller file and scored against the start point with the reference integrator.
#include <fmt/format.h>

#include <filesystem>
#include <limits>
#include <memory>

#include "config/paths.hpp"
#include "config/run_config.hpp"
#include "config/toml_reader.hpp"
#include "control/pi.hpp"
#include "eval/baselines.hpp"
#include "eval/compare.hpp"
#include "eval/runner.hpp"
#include "eval/tuner.hpp"
#include "tools/commands.hpp"
#include "train/run_folder.hpp"
#include "util/seeds.hpp"

namespace buckrl::tools {

namespace {

struct TuneArgs {
  std::string config;
  std::string start = "pi";
  std::string out;
  std::string name = "pi-tuned";
  std::string platform;  // a scenario whose [platform] every case runs on (empty = ideal)
  int plants = 6;
  int env_id = 200000;  // apart from the training environments and from `robustness`
  std::string search = "global";
  int grid = 3;
  int budget = 600;
  // What pi-tuned.toml was tuned with: a start-up without a volts-high overshoot, which the
  // objective alone would trade for a faster load step.
  double max_overshoot_v = 0.2;  // 0 = no bound
  double soft_start_s = 5e-4;    // 0 = none
  bool quiet = false;
};

eval::TuneOptions tune_options(const TuneArgs& a) {
  if (a.plants < 0) throw config::ConfigError("--plants: must be >= 0");
  if (a.env_id < 0) throw config::ConfigError("--env-id: must be >= 0");
  if (a.out.empty()) throw config::ConfigError("--out: name the controller file to write");
  eval::TuneOptions o;
  if (a.search != "global" && a.search != "grid")
    throw config::ConfigError(fmt::format("--search {}: expected global or grid", a.search));
  o.search = a.search == "global" ? eval::TuneSearch::kGlobal : eval::TuneSearch::kGrid;
  o.grid = a.grid;
  o.budget = a.budget;
  if (!(a.max_overshoot_v >= 0.0))
    throw config::ConfigError(
        fmt::format("--max-overshoot {}: must be >= 0 V (0 = no bound)", a.max_overshoot_v));
  o.startup_overshoot_max_v =
      a.max_overshoot_v > 0.0 ? a.max_overshoot_v : std::numeric_limits<double>::infinity();
  o.sim.integrator = sim::IntegratorKind::kRk4;  // held against CVODE by the integrator tests
  if (Status e = eval::validate(o); !e.ok()) throw config::ConfigError("tune: " + e.message());
  o.progress = [quiet = a.quiet](const eval::TuneProgress& p) {
    if (quiet || (p.evaluation % 10 != 0 && p.evaluation != p.budget)) return;
    fmt::print(stderr,
               "  {:>4}/{} {:<11} best {:9.2f}  kvp {:.4g} kvi {:.4g} kcp {:.4g} kci {:.4g}\n",
               p.evaluation, p.budget, p.phase, p.best_cost, p.best.kvp, p.best.kvi, p.best.kcp,
               p.best.kci);
  };
  return o;
}

control::PiConfig start_point(const std::string& start, const eval::Scenario& s) {
  if (start == "pi") return s.pi;
  if (!start.starts_with("pi:"))
    throw config::ConfigError(fmt::format("--start {}: expected pi or pi:FILE", start));
  return eval::load_controller_file(start.substr(3), s).pi;
}

void write_result(const TuneArgs& a, const eval::TuneResult& r, const std::string& config_path,
                  std::size_t corners, std::uint64_t seed) {
  eval::ControllerFile f;
  f.name = a.name;
  f.description = fmt::format(
      "double-loop PI tuned by buckrl tune on {} (3 paper scenarios, {} corners, {} plants, "
      "seed {})",
      std::filesystem::path(config_path).filename().string(), corners, a.plants, seed);
  f.pi = r.best;
  const std::string config_shown = a.config.empty() ? "deploy/configs/default.toml" : a.config;
  if (!a.platform.empty())
    f.description += fmt::format(", on the platform and power stage of {}", a.platform);
  eval::write_controller_file(
      a.out, f,
      {fmt::format("buckrl tune --config {} --plants {} --env-id {} --search {}{} --budget {}{} "
                   "--soft-start {:g} --max-overshoot {:g}",
                   config_shown, a.plants, a.env_id, a.search,
                   a.search == "grid" ? fmt::format(" --grid {}", a.grid) : "", a.budget,
                   a.platform.empty() ? "" : " --platform " + a.platform, a.soft_start_s,
                   a.max_overshoot_v),
       fmt::format("objective {:.2f} (start {:.2f}{}), {} evaluations", r.cost.cost,
                   r.start_cost.cost, r.start_cost.feasible() ? "" : ", infeasible",
                   r.evaluations)});
}

int run_tune(const TuneArgs& a) {
  eval::TuneOptions o = tune_options(a);
  const std::string config_path = a.config.empty() ? config::default_config_path() : a.config;
  config::RunConfig c = config::load_run_config(config_path);
  std::vector<eval::Scenario> paper;
  for (const std::string& n : train::paper_scenarios()) paper.push_back(eval::load_scenario(n));
  if (!a.platform.empty()) {
    // The scenario's digital platform and power-stage parasitics: every case inherits them.
    const eval::Scenario on = eval::load_scenario(a.platform);
    sim::copy_parasitics(on.plant, c.plant);
    for (eval::Scenario& s : paper) {
      s = eval::with_parasitics(s, on.plant);
      s.platform = on.platform;
    }
  }
  const std::uint64_t seed = util::env_seed(c.seed, static_cast<std::uint64_t>(a.env_id));
  const eval::TuningCases tc =
      eval::tuning_cases(paper, c.plant, c.randomize, c.vref_v, a.plants, seed);
  control::PiConfig start = start_point(a.start, tc.cases[0]);
  start.soft_start_s = a.soft_start_s;
  fmt::print(stderr,
             "buckrl tune: {} cases (3 paper scenarios, {} corners and {} random plants of {}, "
             "seed {}), {} search, budget {}\n",
             tc.cases.size(), tc.corners, a.plants, config_path, seed,
             a.search == "grid" ? fmt::format("grid {}^4", a.grid) : std::string("global"),
             a.budget);
  const eval::TuneResult r = eval::tune_pi(start, tc.cases, o);
  if (!r.found_feasible) {
    fmt::print(stderr,
               "buckrl tune: no feasible gains in {} evaluations (every point limit-cycled, "
               "offset, broke the current limit, overshot the start-up by more than "
               "--max-overshoot or collapsed); nothing written\n",
               r.evaluations);
    return 1;
  }
  write_result(a, r, config_path, tc.corners, seed);
  fmt::print(
      "tuned: kvp {:.4g} kvi {:.4g} kcp {:.4g} kci {:.4g}; objective {:.2f} (start {:.2f}); "
      "written to {}\n",
      r.best.kvp, r.best.kvi, r.best.kcp, r.best.kci, r.cost.cost, r.start_cost.cost, a.out);
  // Scored with the reference integrator against the start point.
  for (std::size_t k = 0; k < paper.size(); ++k) {
    control::DoubleLoopPi tuned(r.best, a.name), from(start, "start");
    const eval::Metrics mt = eval::evaluate(paper[k], tuned, {}).metrics;
    const eval::Metrics ms = eval::evaluate(paper[k], from, {}).metrics;
    fmt::print("  {}: {}\n", paper[k].name, eval::compare_metrics(mt, ms).summary("start"));
  }
  return 0;
}

}  // namespace

Handler add_tune(CLI::App& tu) {
  auto a = std::make_shared<TuneArgs>();
  tu.add_option("--config", a->config,
                "the plant space: its [randomize] (default: deploy/configs/default.toml)");
  tu.add_option("--start", a->start, "start point: pi (Table II) or pi:FILE")
      ->capture_default_str();
  tu.add_option("-o,--out", a->out, "controller file to write (load it with -c pi:FILE)")
      ->required();
  tu.add_option("--name", a->name, "controller name in the file")->capture_default_str();
  tu.add_option(
      "--platform", a->platform,
      "a scenario (name or file) whose [platform] and parasitics every case runs on: delay, ADC, "
      "DPWM (default: the ideal sampled controller)");
  tu.add_option("-n,--plants", a->plants, "plants drawn from the plant space")
      ->capture_default_str();
  tu.add_option("--env-id", a->env_id, "plant stream: seed = run.seed + env id")
      ->capture_default_str();
  tu.add_option("--search", a->search,
                "global (a seeded random search over wide log ranges of every gain) or grid "
                "(a coarse grid around --start), then Nelder-Mead")
      ->capture_default_str();
  tu.add_option("--grid", a->grid, "--search grid: values per gain")->capture_default_str();
  tu.add_option("--budget", a->budget, "objective evaluations in all (grid included)")
      ->capture_default_str();
  tu.add_option("--max-overshoot", a->max_overshoot_v,
                "start-up overshoot (V) above which gains are infeasible (0 = no bound)")
      ->capture_default_str();
  tu.add_option("--soft-start", a->soft_start_s,
                "the PI's soft-start time constant (s), kept while the gains are searched "
                "(0 = none)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1.0));
  tu.add_flag("-q,--quiet", a->quiet, "no progress lines");
  return [a] { return run_tune(*a); };
}

}  // namespace buckrl::tools
