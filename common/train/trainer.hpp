#pragma once
/// `buckrl train --local`: simulator and learner in one process.
///
/// The loop: an rl::ExperienceCollector acts epsilon-greedily on every lane of the vector env
/// and forms n-step transitions; an rl::LearnerCore inserts them into the prioritized replay
/// and trains as much as its rate limiter allows (the same collector and core as buckrl-actor
/// and buckrl-learner). Writes the run folder (train::RunFolder), and at the end the
/// evaluation of best.ckpt against the PI in eval/. Deterministic for a fixed seed.

#include <atomic>
#include <cstdint>
#include <string>
#include <vector>

#include "config/run_config.hpp"
#include "rl/learner_core.hpp"
#include "train/run_folder.hpp"

namespace buckrl::train {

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
  std::string best_checkpoint;  ///< best.ckpt: the best on validation, else the last weights.
  double best_validation_score = 0.0;
};

/// Trains until train.total_env_steps, train.time_limit_s or `*options.stop`. Throws
/// std::runtime_error for a failed replay operation or an unwritable run folder, and whatever
/// loading `options.resume` throws (naming the file).
TrainSummary train_local(const config::RunConfig& config, const TrainOptions& options);

/// The learner-core settings of run config `c` (the replay seed: util::replay_seed).
rl::LearnerCoreConfig learner_core_config(const config::RunConfig& c);

}  // namespace buckrl::train
