#pragma once
/// Checkpoint selection shared by the local trainer and the distributed learner: every
/// `train.validate_every_updates` updates the greedy policy runs the validation scenarios
/// (not the paper's: no tuning on the test set); the best so far is written as best.ckpt and
/// every score is logged to validation.csv.
///
/// Score (lower is better), lexicographic: 10^4 per metric the policy loses to the Table II
/// PI on the validation scenarios (eval::compare_metrics), 100 per metric it loses to the
/// strongest baseline (train.strongest_baseline), plus the total IAE (V s, validation_total_iae).
/// With `train.validation_noise_seeds` n > 1 every scenario runs on n noise streams, losses
/// are counted over them (eval::compare_over_seeds) and the IAE is their mean: on a noisy
/// platform one stream makes a metric's verdict a coin toss.
/// The metric counts come first because IAE alone rewards a fast start-up whatever its
/// overshoot, and ripple or offset hardly move it.

#include <cstdint>
#include <fstream>
#include <string>
#include <utility>
#include <vector>

#include "config/run_config.hpp"
#include "control/controller.hpp"
#include "eval/metrics.hpp"
#include "eval/report.hpp"
#include "eval/runner.hpp"
#include "eval/scenario.hpp"
#include "rl/dqn.hpp"

namespace buckrl::train {

/// The fast evaluation used for validation (RK4 switched model, one trace point per segment).
sim::SimulatorOptions validation_options();

/// `s` on the parasitics of `plant` and on `platform` where `c` models them (a drawn plant's, in
/// robustness), each left as `s` has it where `c` does not.
eval::Scenario with_run_effects(eval::Scenario s, const config::RunConfig& c,
                                const sim::PlantParams& plant, const sim::PlatformConfig& platform);
/// `s` on the run's nominal parasitics and platform where `c` models them (mcu.toml: paper-900w
/// becomes mcu-900w), else `s` itself. Validation and the run folder's evaluations use it.
inline eval::Scenario with_run_effects(eval::Scenario s, const config::RunConfig& c) {
  return with_run_effects(std::move(s), c, c.plant, c.platform);
}

/// The IAE part of the selection score for one evaluated run of `s`: the sum of IAE over every
/// event (V s), plus 100 V for the remaining time of a run that collapses. Lower is better.
double validation_iae(const eval::Scenario& s, const eval::Evaluated& e);

/// validation_iae of `policy` summed over `scenarios` (each run with validation_options()).
double validation_total_iae(const std::vector<eval::Scenario>& scenarios,
                            control::Controller& policy);

/// The lowest score validation.csv at `csv_path` marks as a new best; infinity if none.
double best_logged_score(const std::string& csv_path);

class CheckpointSelector {
 public:
  /// `resolved_toml` goes into best.ckpt; `start_updates` is where counting starts. A resumed
  /// run (start_updates > 0) into a folder that holds validation.csv and best.ckpt appends
  /// to the log and keeps that best score.
  CheckpointSelector(const config::RunConfig& c, std::string resolved_toml,
                     const std::string& run_dir, std::uint64_t start_updates);

  bool enabled() const { return every_ > 0 && !scenarios_.empty(); }
  /// Validates if `validate_every_updates` have passed since the last validation.
  void maybe_validate(const rl::Dqn& dqn, std::uint64_t env_steps);
  /// Validates now (also at the end of a run); no-op when disabled or before any update.
  void validate(const rl::Dqn& dqn, std::uint64_t env_steps);

  bool has_best() const;
  const std::string& best_path() const { return best_path_; }
  double best_score() const { return best_score_; }

 private:
  const config::RunConfig& c_;
  std::string resolved_;
  std::string best_path_;
  std::uint64_t every_, last_;
  std::vector<eval::Scenario> scenarios_;
  int seeds_;  // noise streams per scenario: eval::with_noise_seed(scenario, 0 .. seeds_ - 1)
  // Per validation scenario, per noise stream: the paper's PI, and train.strongest_baseline.
  std::vector<std::vector<eval::Metrics>> pi_metrics_, strongest_metrics_;
  double best_score_;
  std::ofstream log_;
};

}  // namespace buckrl::train
