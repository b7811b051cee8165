#pragma once
/// `buckrl train --local`: simulator and learner in one process.
///
/// The loop: act epsilon-greedily on every lane of the vector env, accumulate n-step
/// transitions, insert them into the prioritized replay, and train under a rate limiter
/// (updates per inserted transition, after a minimum replay size). Writes into the run folder:
/// config.toml (resolved), curves.csv and curves.png, policy.ckpt (periodic and final),
/// validation.csv and best.ckpt (the best greedy policy on the validation scenarios), and at the
/// end the evaluation of best.ckpt against the PI in eval/. Deterministic for a fixed seed.

#include <atomic>
#include <functional>
#include <string>
#include <vector>

#include "config/run_config.hpp"
#include "control/controller.hpp"
#include "eval/report.hpp"
#include "eval/scenario.hpp"
#include "rl/learner_core.hpp"

namespace buckrl::train {

/// The paper's three scenarios, on which every run is evaluated against the PI.
inline std::vector<std::string> paper_scenarios() {
  return {"paper-startup", "paper-500w", "paper-900w"};
}

struct TrainOptions {
  std::string run_dir;
  bool quiet = false;
  const std::atomic<bool>* stop = nullptr;  ///< Set by a signal handler to end cleanly.
  std::vector<std::string> eval_scenarios = paper_scenarios();
  bool evaluate = true;
  std::string resume;  ///< Checkpoint to resume from (weights, Adam, counters, replay if any).
};

struct TrainSummary {
  std::uint64_t env_steps = 0;
  std::uint64_t updates = 0;
  double wall_s = 0.0;
  double env_steps_per_s = 0.0;
  double updates_per_s = 0.0;
  double last_mean_return = 0.0;
  std::uint64_t episodes = 0;
  std::string checkpoint;       ///< The last weights (policy.ckpt).
  std::string best_checkpoint;  ///< The best on validation (best.ckpt), else the last.
  double best_validation_score = 0.0;
};

/// The IAE part of the checkpoint-selection score (train::CheckpointSelector adds the metrics
/// lost to the baselines) of `policy` on `scenarios`: the sum of IAE over every event (V s),
/// plus 100 V for the remaining time of any run that collapses. Lower is better.
double validation_total_iae(const std::vector<eval::Scenario>& scenarios,
                            control::Controller& policy);

/// validation_total_iae for one evaluated run of `s`.
double validation_iae(const eval::Scenario& s, const eval::Evaluated& e);

/// The fast evaluation used for validation (RK4 switched model, one trace point per segment).
sim::SimulatorOptions validation_options();

TrainSummary train_local(const config::RunConfig& config, const TrainOptions& options);

/// Header of curves.csv, the training-curve file of every run folder (local or distributed).
inline constexpr const char* kCurvesHeader =
    "env_steps,updates,wall_s,env_steps_per_s,updates_per_s,loss,mean_q,episodes,mean_return,"
    "epsilon,replay_size,grad_norm";
/// One row of curves.csv: rates over the row's interval, means over its updates.
struct CurvesRow {
  std::uint64_t env_steps = 0, updates = 0, episodes = 0, replay_size = 0;
  double wall_s = 0.0, env_steps_per_s = 0.0, updates_per_s = 0.0;
  rl::UpdateMeans means;
  double mean_return = 0.0, epsilon = 0.0;
};
/// The row as kCurvesHeader orders it, with the newline.
std::string format_curves_row(const CurvesRow& r);
/// The learner-core settings of run config `c` (the replay seed is c.seed + 7777).
rl::LearnerCoreConfig learner_core_config(const config::RunConfig& c);
/// Draws curves.csv as a PNG with gnuplot (return, loss, mean Q, epsilon and replay size);
/// warns on stderr if gnuplot fails.
void plot_curves(const std::string& csv_path, const std::string& png_path);

/// Scores `policy_ckpt` and the PI on each scenario; writes SCENARIO.png, SCENARIO.json and a
/// summary table (returned) into `out_dir`.
std::string evaluate_against_pi(const std::string& policy_ckpt,
                                const std::vector<std::string>& scenarios,
                                const std::string& out_dir);

}  // namespace buckrl::train
