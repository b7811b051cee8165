#pragma once
/// Metric-by-metric comparison of two controllers on one scenario: the verdict behind
/// "beats the PI on every metric".

#include <string>
#include <vector>

#include "eval/metrics.hpp"

namespace buckrl::eval {

/// Differences smaller than these are ties: they are below what the metric resolves. Both
/// controllers sit at the PWM ripple floor and near zero mean error once they regulate, so a
/// strict "less than" would turn noise in the fourth digit into a verdict.
struct CompareTolerances {
  double voltage_v = 2e-3;  ///< Peak deviation, |steady mean error|, ripple (V).
  double time_s = 50e-6;    ///< Settling and rise times: one switching period (s).
  double iae_rel = 0.01;    ///< IAE, relative to the larger of the two.
};

/// One metric of one event. Every metric is "lower is better"; a settling time that never
/// happened counts as infinitely long.
struct MetricComparison {
  std::string event;   ///< e.g. "300->900W @0.08s".
  std::string metric;  ///< e.g. "peak_v", "settle_0p2pct_s".
  double candidate = 0.0;
  double baseline = 0.0;
  int outcome = 0;  ///< +1 candidate better, 0 tie, -1 candidate worse.
};

struct Comparison {
  std::vector<MetricComparison> metrics;
  int wins = 0, ties = 0, losses = 0;
  /// False when either run stopped early: then events or windows are missing.
  bool complete = true;
  /// The candidate is at least as good on every metric (within the tolerances) and complete.
  bool beats_on_every_metric() const { return complete && losses == 0 && wins > 0; }
  /// Events where the candidate's inductor current broke the scenario's rating: the losses
  /// on metric "current_limit". O(metrics).
  int current_violations() const;
  /// One line: "beats the PI on every metric (15 better, 3 tied)" or the metrics it loses.
  std::string summary(const std::string& baseline_name) const;
};

/// Compares `candidate` with `baseline` event by event (the same scenario, so the same
/// events): peak deviation, rise time (start-up), settling into +-1 % and +-0.2 %, |steady
/// mean error|, ripple and IAE, and the current limit (a loss when the candidate's peak iL
/// breaks the rating, a win when only the baseline's does, else a tie). Pure function;
/// O(events).
Comparison compare_metrics(const Metrics& candidate, const Metrics& baseline,
                           const CompareTolerances& tol = {});

/// Pairs needed for a verdict over `pairs` noise seeds: all but a quarter (5 of 6, 6 of 8).
int seed_quorum(int pairs);

/// compare_metrics over noise seeds, paired: candidate[k] and baseline[k] ran on the same
/// noise stream k. A metric is better (worse) when compare_metrics calls it so on at least
/// seed_quorum of the pairs, else a tie: on a noisy platform one stream is one sample, and the
/// same controller's figures move between streams by more than the tolerances. Reported values
/// are the means over the seeds. Incomplete when any pair is, or when the sizes differ or are
/// 0. Pure function; O(seeds x events).
Comparison compare_over_seeds(const std::vector<Metrics>& candidate,
                              const std::vector<Metrics>& baseline,
                              const CompareTolerances& tol = {});

}  // namespace buckrl::eval
