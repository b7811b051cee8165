// buckrl: the user-facing command. Subcommands: eval, scenarios, train.
#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <cstdio>
#include <memory>

#include "control/pi.hpp"
#include "config/toml_reader.hpp"
#include "eval/metrics.hpp"
#include "eval/report.hpp"
#include "eval/runner.hpp"
#include "eval/scenario.hpp"

namespace {

using namespace buckrl;

constexpr int kExitUsage = 2;  // bad input of any kind
constexpr int kExitRunFailed = 3;  // a run collapsed, diverged or the solver failed

struct EvalArgs {
  std::vector<std::string> controllers{"pi"};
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
  if (spec == "pi") return std::make_unique<control::DoubleLoopPi>(s.pi);
  if (spec.starts_with("duty:")) {
    const std::string v = spec.substr(5);
    char* end = nullptr;
    const double d = std::strtod(v.c_str(), &end);
    if (v.empty() || end != v.c_str() + v.size() || !(d >= 0.0 && d <= 1.0))
      throw config::ConfigError(fmt::format("--controller {}: duty must be a number in [0, 1]", spec));
    return std::make_unique<control::ConstantDuty>(d);
  }
  throw config::ConfigError(
      fmt::format("--controller {}: unknown controller (expected pi or duty:D)", spec));
}

int run_eval(const EvalArgs& a) {
  eval::Overrides overrides;
  for (const auto& kv : a.sets) {
    std::pair<std::string, double> o;
    if (auto e = eval::parse_override(kv, o); !e.empty())
      throw config::ConfigError(fmt::format("--set {}: {}", kv, e));
    overrides.push_back(o);
  }
  const eval::Scenario s = eval::load_scenario(a.scenario, overrides);
  sim::SimulatorOptions opt;
  if (!sim::parse_fidelity(a.model, opt.fidelity))
    throw config::ConfigError(fmt::format("--model {}: expected switched or averaged", a.model));
  if (!sim::parse_integrator_kind(a.integrator, opt.integrator))
    throw config::ConfigError(fmt::format("--integrator {}: expected cvode, erk or rk4", a.integrator));
  if (a.rk4_substeps < 1) throw config::ConfigError("--rk4-substeps: must be >= 1");
  opt.integrator_options.rk4_substeps = a.rk4_substeps;

  std::vector<std::unique_ptr<control::Controller>> controllers;
  for (const auto& c : a.controllers) controllers.push_back(make_controller(c, s));

  std::vector<eval::Evaluated> results;
  for (auto& c : controllers) {
    eval::Evaluated e;
    e.run = eval::run_scenario(s, *c, opt);
    e.metrics = eval::compute_metrics(s, e.run);
    results.push_back(std::move(e));
  }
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
  if (a.json) fmt::print("{}\n", j.dump(2));
  else fmt::print("{}", eval::format_table(s, results));
  for (const auto& r : results)
    if (r.run.status != eval::RunStatus::kOk) return kExitRunFailed;
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"buckrl: learned voltage controllers for buck converters with constant power loads"};
  app.require_subcommand(1);
  app.set_help_all_flag("--help-all", "help for every subcommand");

  EvalArgs ea;
  CLI::App* ev = app.add_subcommand("eval", "score controllers on a scenario (metrics, bound ratios, plots)");
  ev->add_option("-c,--controller", ea.controllers, "pi | duty:D (repeat to overlay several)")->capture_default_str();
  ev->add_option("-s,--scenario", ea.scenario, "scenario name or path to a .toml file")->capture_default_str();
  ev->add_option("--model", ea.model, "switched | averaged")->capture_default_str();
  ev->add_option("--integrator", ea.integrator, "cvode | erk | rk4")->capture_default_str();
  ev->add_option("--rk4-substeps", ea.rk4_substeps, "RK4 steps per segment")->capture_default_str();
  ev->add_option("--set", ea.sets, "override a [plant] key, e.g. --set inductance_h=1e-3");
  ev->add_option("--plot", ea.plot, "write a plot (.png or .svg)");
  ev->add_option("--csv", ea.csv, "write the trace as CSV (one file per controller)");
  ev->add_option("--json-file", ea.json_file, "write the JSON report to a file");
  ev->add_flag("--json", ea.json, "print the JSON report on stdout instead of the table");

  CLI::App* sc = app.add_subcommand("scenarios", "list the scenarios");
  CLI::App* tr = app.add_subcommand("train", "train a DQN controller");
  tr->allow_extras();

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : kExitUsage;
  }
  try {
    if (*ev) return run_eval(ea);
    if (*sc) {
      fmt::print("scenarios in {}:\n", eval::scenario_dir());
      for (const auto& n : eval::list_scenarios()) {
        const eval::Scenario s = eval::load_scenario(n);
        fmt::print("  {:<22} {}\n", n, s.description);
      }
      return 0;
    }
    if (*tr) {
      fmt::print(stderr, "buckrl train: not available yet (the learner is the next milestone)\n");
      return kExitUsage;
    }
  } catch (const config::ConfigError& e) {
    fmt::print(stderr, "buckrl: {}\n", e.what());
    return kExitUsage;
  } catch (const std::exception& e) {
    fmt::print(stderr, "buckrl: error: {}\n", e.what());
    return 1;
  }
  return 0;
}
