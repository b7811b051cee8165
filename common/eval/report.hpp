#pragma once
/// Human and machine outputs of an evaluation: a terminal table, JSON, CSV traces, plots.

#include <array>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "eval/compare.hpp"
#include "eval/metrics.hpp"
#include "eval/runner.hpp"
#include "eval/scenario.hpp"

namespace buckrl::eval {

struct Evaluated {
  RunResult run;
  Metrics metrics;
  /// The metrics under further noise seeds (with_noise_seed 1, 2, ...); empty = one seed.
  std::vector<Metrics> seed_metrics;
};

/// `s` with its platform's noise stream moved to seed s.platform.seed + k (k = 0: `s`).
Scenario with_noise_seed(const Scenario& s, int k);

/// The verdict of `candidate` against `baseline`: compare_over_seeds when both ran the same
/// further noise seeds, else compare_metrics on their one run. O(seeds x events).
Comparison compare(const Evaluated& candidate, const Evaluated& baseline);

/// Runs `controller` on `s` and computes its metrics.
Evaluated evaluate(const Scenario& s, control::Controller& controller,
                   const sim::SimulatorOptions& options);
/// The same for the scenario's own double-loop PI (its [pi] gains), the reference of every
/// verdict.
Evaluated evaluate_pi(const Scenario& s, const sim::SimulatorOptions& options);

/// Fixed-width table, one row per controller and event.
std::string format_table(const Scenario& s, const std::vector<Evaluated>& results);

/// {better, tied, worse, complete, beats_on_every_metric, worse_metrics: ["EVENT METRIC"...]}.
nlohmann::json to_json(const Comparison& c);

/// The baseline every learned policy must beat besides the paper's PI: the strongest classical
/// controller the project has (eval/baselines.hpp, README "Baselines").
inline constexpr const char* kStrongestBaseline = "pi-tuned";
/// The baselines verdicts are given against, in this order: the paper's PI, the tuned PI, the
/// two strongest on an MCU (docs/results.md): the PI retuned there and sliding mode, and the
/// near-time-optimal controllers (toc, toc-margin, toc-identify, toc-mcu: control/toc.hpp);
/// toc-margin, toc landing 0.07 V low from below, is the strongest on the nominal plant, and
/// toc-identify, the same on L and C identified from the start-up, off it.
inline constexpr std::array<const char*, 8> kVerdictBaselines{
    "pi",  kStrongestBaseline, "pi-tuned-mcu", "smc",
    "toc", "toc-margin",       "toc-identify", "toc-mcu"};
/// The baselines a policy is scored beside the paper's PI, by `buckrl eval` (no -c) and by
/// `train`'s final report: the tuned PI it is trained against and the near-time-optimal
/// controllers on the nominal plant and off it.
inline constexpr std::array<const char*, 4> kPolicyBaselines{kStrongestBaseline, "toc",
                                                             "toc-margin", "toc-identify"};
/// How a verdict names baseline `name`: "PI" for the paper's, else the name.
std::string baseline_label(const std::string& name);

/// The result of the controller named `name`, or null.
const Evaluated* find_result(const std::vector<Evaluated>& results, const std::string& name);
/// The result of the controller named "pi", or null.
const Evaluated* find_pi(const std::vector<Evaluated>& results);

/// For each baseline of kVerdictBaselines among the results, one line per other controller
/// that is not itself one of them: its eval::compare_metrics verdict ("dqn: beats the PI on
/// every metric (...)"); then each "dqn..." against each "hold:..." (a policy against its law
/// alone). Empty when no baseline ran.
std::string format_verdicts(const std::vector<Evaluated>& results);

/// JSON of the scenario, each controller's status and metrics; absent values are null. Every
/// controller gets "versus": {BASELINE: compare_metrics} for each baseline of
/// kVerdictBaselines among the results other than itself, and "versus_pi" as before.
nlohmann::json to_json(const Scenario& s, const std::vector<Evaluated>& results);

/// Writes the trace as CSV with a header row; throws std::runtime_error on I/O failure.
void write_trace_csv(const std::string& path, const RunResult& run);

struct PlotOptions {
  std::string title;
  double zoom_half_width_s = 0.01;  ///< Half-width of the per-event zoom panels (s).
};

/// Writes gnuplot `commands` to `script`, runs gnuplot on it and removes the script (and the
/// captured stderr) again. Throws std::runtime_error naming `what` with gnuplot's stderr when
/// the script cannot be written or gnuplot fails (missing, or a bad script). Blocks.
void run_gnuplot(const std::string& script, const std::string& commands, const std::string& what);

/// Plots vo and iL of every run against time (PNG if `path` ends in .png, SVG if .svg), with a
/// zoom panel per load event and the time-optimal bound marked. Runs gnuplot; throws
/// std::runtime_error naming the problem if it is missing or fails.
void plot_runs(const std::string& path, const Scenario& s, const std::vector<Evaluated>& results,
               const PlotOptions& options);

}  // namespace buckrl::eval
