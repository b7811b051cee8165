#pragma once
/// `buckrl report`: one HTML page (report.html and its PNG files) that reproduces the paper's
/// evaluation figure by figure, each beside what buckrl measures and the time-optimal bound:
/// the neuron-count study (Fig. 4), the reward-parameter study (Fig. 5), the 500 W and 900 W
/// responses beside the Table II PI and the strongest baseline (Figs. 6-9), training curves,
/// robustness heat maps over (L, C) and (Vin, CPL power), and the sim-to-real table: the
/// policies and PIs of the ideal plant and of the MCU setup on the MCU scenarios. Every number
/// is computed.

#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

namespace buckrl::report {

/// One policy the report needs: a run of deploy/configs/`config` with `sets` applied.
struct RunSpec {
  std::string name;    ///< Folder name and --runs key, e.g. "paper-m8-n16".
  std::string label;   ///< What it is, e.g. "the paper's MDP, M=8, N=P=16".
  std::string config;  ///< default.toml or paper.toml.
  std::vector<std::string> sets;
  /// Trained in this process (train::train_local) even when ReportOptions::train is set: the
  /// paper's MDP is trained as README "What the paper's MDP achieves" trains it.
  bool local = false;
};
/// default (buckrl's MDP, trained as `buckrl train` does), paper (the paper's MDP as printed:
/// M=4, N=P=8, alpha=1e-2, beta=1e-3), paper-m8-n16, paper-m16-n32, paper-a1e-3-b1e-4 (local):
/// the studies of Figs. 4-5 vary the paper's own MDP, as the paper did; mcu (mcu.toml, the
/// effects randomized) for the sim-to-real table.
std::vector<RunSpec> report_runs();

/// Trains `spec` with train.total_env_steps = `steps` into `dir` (which must then hold
/// best.ckpt and curves.csv). Throws on failure.
using TrainFn = std::function<void(const RunSpec& spec, const std::string& config_path,
                                   const std::string& dir, std::uint64_t steps)>;

struct ReportOptions {
  std::string out_dir;
  /// Existing run folders by RunSpec name (each with best.ckpt, curves.csv, config.toml);
  /// the others are trained into out_dir/runs/NAME.
  std::map<std::string, std::string> runs;
  std::uint64_t steps = 3'000'000;  ///< train.total_env_steps of each run trained here.
  int grid = 6;                     ///< Heat-map cells per axis.
  bool quiet = false;               ///< No progress lines.
  /// How runs are trained; empty = in this process (train::train_local). `buckrl report`
  /// trains as `buckrl train` does: a learner and actors over DDS.
  TrainFn train;
};

struct ReportSummary {
  std::string html;  ///< Path of report.html.
  std::vector<std::string> images;
  double wall_s = 0.0;
  int claims = 0, claims_held = 0;  ///< The paper's claims checked, and how many buckrl reproduces.
};

/// Trains what is missing, evaluates, plots and writes out_dir/report.html. Throws
/// config::ConfigError for an unknown --runs name or a folder without best.ckpt, and
/// std::runtime_error for a failed plot or write (naming the file). Blocks for minutes.
ReportSummary write_report(const ReportOptions& o);

}  // namespace buckrl::report
