#pragma once
/// The folder of one training run, the same for `train --local` and `buckrl-learner`:
///
/// | file                     | written                                                        |
/// |--------------------------|----------------------------------------------------------------|
/// | config.toml              | at construction: the resolved config, every default filled in |
/// | curves.csv, curves.png   | a row per log interval (append_curves); drawn by finish()      |
/// | policy.ckpt              | every train.checkpoint_every_updates, and by finish()          |
/// | weights.ckpt             | every train.weights_every_s: no replay, for a kill -9          |
/// | validation.csv, best.ckpt| checkpoint selection (train::CheckpointSelector)               |
/// | evals.csv                | each evaluate_paper(): verdicts against the Table II PI        |
/// | eval/                    | evaluate_against_pi() of best.ckpt, after the run              |
///
/// Contract: not thread-safe (one per run, used by the thread that trains). Every method that
/// writes throws std::runtime_error naming the file it could not write.

#include <chrono>
#include <cstdint>
#include <fstream>
#include <string>
#include <vector>

#include "config/run_config.hpp"
#include "eval/compare.hpp"
#include "eval/report.hpp"
#include "eval/scenario.hpp"
#include "rl/checkpoint.hpp"
#include "rl/learner_core.hpp"
#include "train/selector.hpp"

namespace buckrl::train {

/// The paper's three scenarios, on which every run is evaluated against the PI.
inline std::vector<std::string> paper_scenarios() {
  return {"paper-startup", "paper-500w", "paper-900w"};
}

/// Header of curves.csv.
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

/// One paper scenario of evaluate_paper: the policy's run, then the PI's, and their verdict.
struct PaperEval {
  const eval::Scenario* scenario = nullptr;
  std::vector<eval::Evaluated> results;  ///< {policy, Table II PI}
  eval::Comparison against_pi;
};

class RunFolder {
 public:
  /// Creates `dir`, removes the *.tmp files a crashed run left, and writes config.toml;
  /// `start_updates` is the update count a resumed run starts from (validation and checkpoint
  /// periods count from it).
  RunFolder(const config::RunConfig& c, const std::string& dir, std::uint64_t start_updates);

  const std::string& dir() const { return dir_; }
  /// config.toml's text, also embedded in every checkpoint.
  const std::string& resolved_toml() const { return resolved_; }
  const std::string& checkpoint_path() const { return ckpt_; }
  const std::string& weights_path() const { return weights_; }
  /// best.ckpt once finish() ran or a validation improved, else policy.ckpt.
  std::string best_checkpoint() const;
  double best_score() const { return selector_.best_score(); }

  /// Call after every update: validates when train.validate_every_updates have passed, and
  /// writes policy.ckpt when train.checkpoint_every_updates have (and best.ckpt while no
  /// validation has written one), and checks the replay's sum tree
  /// (rl::PrioritizedReplay::check_and_rebuild) every min(checkpoint period, 20 000) updates.
  void after_update(rl::LearnerCore& core, std::uint64_t env_steps);
  /// Waits for the periodic checkpoint being written in the background; rethrows its failure.
  void wait_for_checkpoint() { writer_.wait(); }
  /// Writes policy.ckpt now (with the replay if train.checkpoint_replay); atomic on disk.
  void save_checkpoint(const rl::LearnerCore& core, std::uint64_t env_steps) const;
  /// Appends a row to curves.csv and flushes it.
  void append_curves(const CurvesRow& row);
  /// The greedy policy of `critic` on the paper's scenarios (the fast validation model) beside
  /// the Table II PI, whose runs are made once; appends each verdict to evals.csv. O(scenarios x
  /// simulated periods); milliseconds per scenario.
  const std::vector<PaperEval>& evaluate_paper(const rl::Critic& critic, double elapsed_s,
                                               std::uint64_t updates, std::uint64_t version);
  /// The end of a run: policy.ckpt, a last validation, best.ckpt (a copy of policy.ckpt if no
  /// validation ran, as after every periodic checkpoint until one does) and curves.png (a
  /// warning on stderr if gnuplot cannot draw it).
  void finish(const rl::LearnerCore& core, std::uint64_t env_steps);

  /// How long the periodic checkpoints held up training (serializing; the disk write runs in
  /// a background thread, rl::CheckpointWriter).
  struct Stalls {
    int count = 0;
    double total_s = 0.0, max_s = 0.0;
  };
  const Stalls& checkpoint_stalls() const { return stalls_; }

 private:
  /// What every checkpoint of this run carries beside the weights.
  rl::CheckpointMeta meta(std::uint64_t env_steps) const;

  const config::RunConfig& c_;
  std::string dir_, resolved_, ckpt_, weights_;
  std::chrono::steady_clock::time_point last_weights_ = std::chrono::steady_clock::now();
  CheckpointSelector selector_;
  static constexpr std::uint64_t kTreeCheckEvery = 20'000;
  std::uint64_t last_ckpt_, last_check_;
  std::ofstream curves_, evals_;
  double wall_offset_s_ = 0.0;  // a resumed run's last curves row's wall_s
  std::vector<eval::Scenario> paper_;
  std::vector<PaperEval> paper_evals_;
  rl::CheckpointWriter writer_;
  Stalls stalls_;
};

/// Resumes `core` from `path` (weights, Adam state, counters, and the replay if saved), then
/// takes the weights of the weights.ckpt beside it when that one has more updates (a learner
/// killed with -9 keeps its last weights, and the last full checkpoint's replay). Returns the
/// metadata the weights came from; `note` says what was loaded. Throws what
/// rl::load_checkpoint throws, naming the file.
rl::CheckpointMeta resume_from(const std::string& path, rl::LearnerCore& core, std::string& note);

/// Draws a curves.csv as a PNG with gnuplot (return, loss, mean Q, epsilon and replay size);
/// warns on stderr if gnuplot fails.
void plot_curves(const std::string& csv_path, const std::string& png_path);

/// Scores `policy_ckpt`, the Table II PI, the tuned PI of training (eval::kStrongestBaseline),
/// toc and toc-margin (the strongest classical controllers on the nominal plant), and the laws the
/// policy supervises (held_laws: what learning adds) on each scenario (CVODE); writes SCENARIO.png,
/// SCENARIO.json and summary.txt (the tables) into `out_dir`.
struct FinalReport {
  std::string tables;    ///< Per scenario the table and every verdict (summary.txt).
  std::string verdicts;  ///< The policy's verdicts only, one line each, named by scenario.
  /// The verdicts and where the tables and plots are: what a terminal shows at the end.
  std::string short_text(const std::string& out_dir) const;
};
FinalReport evaluate_against_pi(const std::string& policy_ckpt,
                                const std::vector<std::string>& scenarios,
                                const std::string& out_dir);

}  // namespace buckrl::train
