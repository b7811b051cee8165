// buckrl eval: score controllers on a scenario.
#include <fmt/format.h>

#include <cstdio>
#include <memory>

#include "codegen/pil_controller.hpp"
#include "config/overrides.hpp"
#include "config/toml_reader.hpp"
#include "controllers/registry.hpp"
#include "eval/baselines.hpp"
#include "eval/report.hpp"
#include "eval/runner.hpp"
#include "tools/commands.hpp"

namespace buckrl::tools {

namespace {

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
  int noise_seeds = 1;
};

sim::SimulatorOptions simulator_options(const EvalArgs& a) {
  sim::SimulatorOptions opt;
  if (!sim::parse_fidelity(a.model, opt.fidelity))
    throw config::ConfigError(fmt::format("--model {}: expected switched or averaged", a.model));
  if (!sim::parse_integrator_kind(a.integrator, opt.integrator))
    throw config::ConfigError(
        fmt::format("--integrator {}: expected cvode, erk or rk4", a.integrator));
  if (a.rk4_substeps < 1) throw config::ConfigError("--rk4-substeps: must be >= 1");
  opt.integrator_options.rk4_substeps = a.rk4_substeps;
  return opt;
}

// A policy is scored beside the PI and eval::kPolicyBaselines, unless controllers are named.
std::vector<std::string> controller_specs(const EvalArgs& a) {
  std::vector<std::string> specs = a.controllers;
  if (!a.policy.empty()) specs.insert(specs.begin(), "dqn:" + a.policy);
  if (a.controllers.empty()) specs.push_back("pi");
  if (a.controllers.empty() && !a.policy.empty())
    for (const char* b : eval::kPolicyBaselines) specs.push_back(b);
  return specs;
}

// One CSV per controller when there are several: STEM-CONTROLLER.csv.
void write_csvs(const std::string& csv, const std::vector<eval::Evaluated>& results) {
  for (const auto& r : results) {
    std::string path = csv;
    if (results.size() > 1) {
      const auto dot = path.rfind(".csv");
      std::string tag = r.run.controller;
      for (char& ch : tag)
        if (ch == ':') ch = '_';
      path = fmt::format("{}-{}.csv", dot == std::string::npos ? path : path.substr(0, dot), tag);
    }
    eval::write_trace_csv(path, r.run);
  }
}

void write_json_file(const std::string& path, const nlohmann::json& j) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (!f) throw std::runtime_error(fmt::format("cannot write {}", path));
  fmt::print(f, "{}\n", j.dump(2));
  std::fclose(f);
}

// What each processor-in-the-loop controller measured on the emulated MCU: a line per
// controller, and "mcu" in its JSON result (results are in the controllers' order).
std::string pil_figures(const std::vector<std::unique_ptr<control::Controller>>& controllers,
                        nlohmann::json& j) {
  std::string lines;
  for (std::size_t i = 0; i < controllers.size(); ++i) {
    auto* p = dynamic_cast<codegen::PilController*>(controllers[i].get());
    if (!p) continue;
    const codegen::InstructionStats n = codegen::instruction_stats(p->step_instructions());
    const codegen::StackUse st = p->stack_use();
    const auto& im = p->image();
    j["results"][i]["mcu"] = {
        {"target", "cortex-m4f"},
        {"board", codegen::CrossTarget{}.board},
        {"image_opt", im.opt},
        {"flash_bytes", im.image.flash()},
        {"ram_bytes", im.image.data + im.image.bss},
        {"stack_step_bytes", st.step_bytes},
        {"instructions_per_step",
         {{"min", n.min}, {"median", n.median}, {"max", n.max}, {"steps", n.steps}}}};
    lines += fmt::format(
        "{} on an emulated Cortex-M4F (QEMU mps2-an386, -{}): {} / {} / {} instructions per step "
        "(min / median / max of {}), {} B of stack, {} B flash, {} B RAM\n",
        p->name(), im.opt, n.min, n.median, n.max, n.steps, st.step_bytes, im.image.flash(),
        im.image.data + im.image.bss);
  }
  return lines;
}

int run_eval(const EvalArgs& a) {
  const eval::Scenario s = eval::load_scenario(a.scenario, eval::parse_overrides(a.sets));
  const sim::SimulatorOptions opt = simulator_options(a);
  std::vector<std::unique_ptr<control::Controller>> controllers;
  for (const auto& c : controller_specs(a))
    controllers.push_back(controllers::make_controller(c, s));
  std::vector<eval::Evaluated> results;
  for (auto& c : controllers) results.push_back(eval::evaluate(s, *c, opt));
  // Further noise streams for the verdicts; the table, traces and plots stay the scenario's.
  for (int k = 1; k < a.noise_seeds; ++k) {
    const eval::Scenario sk = eval::with_noise_seed(s, k);
    for (std::size_t i = 0; i < controllers.size(); ++i)
      results[i].seed_metrics.push_back(eval::evaluate(sk, *controllers[i], opt).metrics);
  }
  if (!a.csv.empty()) write_csvs(a.csv, results);
  if (!a.plot.empty()) eval::plot_runs(a.plot, s, results, {});
  nlohmann::json j = eval::to_json(s, results);
  const std::string pil = pil_figures(controllers, j);
  if (!a.json_file.empty()) write_json_file(a.json_file, j);
  if (a.json)
    fmt::print("{}\n", j.dump(2));
  else
    fmt::print("{}{}{}{}", eval::format_table(s, results),
               a.noise_seeds > 1
                   ? fmt::format("verdicts over {} noise seeds (a metric counts where {} of them "
                                 "agree):\n",
                                 a.noise_seeds, eval::seed_quorum(a.noise_seeds))
                   : "",
               eval::format_verdicts(results), pil);
  for (const auto& r : results)
    if (r.run.status != eval::RunStatus::kOk) return kExitRunFailed;
  return 0;
}

}  // namespace

Handler add_eval(CLI::App& ev) {
  auto a = std::make_shared<EvalArgs>();
  ev.add_option(
      "-c,--controller", a->controllers,
      "pi | duty:D | dqn:CHECKPOINT | hold:A:CHECKPOINT (action A held: its law alone); repeat "
      "to overlay; default pi");
  ev.add_option("--policy", a->policy, "a trained policy checkpoint, scored beside the PI");
  ev.add_option("-s,--scenario", a->scenario, "scenario name or path to a .toml file")
      ->capture_default_str();
  ev.add_option("--model", a->model, "switched | averaged")->capture_default_str();
  ev.add_option("--integrator", a->integrator, "cvode | erk | rk4")->capture_default_str();
  ev.add_option("--rk4-substeps", a->rk4_substeps, "RK4 steps per segment")->capture_default_str();
  ev.add_option("--set", a->sets, "override a [plant] key, e.g. --set inductance_h=1e-3");
  ev.add_option("--plot", a->plot, "write a plot (.png or .svg)");
  ev.add_option("--csv", a->csv, "write the trace as CSV (one file per controller)");
  ev.add_option("--json-file", a->json_file, "write the JSON report to a file");
  ev.add_flag("--json", a->json, "print the JSON report on stdout instead of the table");
  ev.add_option("--noise-seeds", a->noise_seeds,
                "verdicts over N noise streams of the scenario's platform (seed, seed + 1, "
                "...): a metric is better or worse where all but a quarter of them agree; the "
                "table is the first stream's")
      ->capture_default_str()
      ->check(CLI::Range(1, 64));
  return [a] { return run_eval(*a); };
}

}  // namespace buckrl::tools
