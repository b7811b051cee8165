#pragma once
/// buckrl-learner: holds the prioritized replay and the DQN; validates and ingests transition
/// batches from any number of actors, trains under a samples-per-insert rate limiter, and
/// broadcasts online and target weights; reports statistics, actor liveness, periodic
/// evaluations; checkpoints periodically and on SIGINT/SIGTERM.

#include <cstdint>
#include <string>

#include "process/process.hpp"

namespace buckrl::learner {

struct LearnerOptions {
  process::ServiceOptions service;
  std::string run_dir = "runs/learner";
  std::uint64_t max_inserted =
      0;                       ///< Stop after this many transitions (0 = train.total_env_steps).
  double time_limit_s = -1.0;  ///< Wall-clock stop (< 0 = train.time_limit_s; 0 = none).
  int publish_every_updates = 50;  ///< Online weights every K updates,
  /// and at most once per this many seconds: every actor's DDS threads take each publication,
  /// so with many actors a publication rate bound by time, not by the update rate, keeps what
  /// they cost the host's cores (and, over unicast, the learner's egress) bounded.
  double publish_interval_s = 0.02;
  int max_updates_per_round = 32;  ///< Updates between two ingest rounds (keeps ingest responsive).
  /// Rate-limiter error buffer (updates): the debt of updates owed to inserts is capped here;
  /// inserts beyond it are kept but not paid for, and the actors are told to slow down.
  double max_owed_updates = 5000;
  double stats_period_s = 0.5;
  double eval_every_s = 5.0;  ///< Greedy evaluation on the paper scenarios beside the PI (0 = off).
  /// Actors that ask for an index (buckrl-actor --actor-index auto) get the lowest free one,
  /// their epsilons spread over max(expected_actors, index + 1).
  int expected_actors = 1;
  std::string resume;
  /// At the budget's end: evaluate best.ckpt on the paper scenarios into eval/ and report.txt.
  bool final_report = false;
  bool quiet = false;
};

int run_learner(const LearnerOptions& options);

}  // namespace buckrl::learner
