#pragma once
/// `buckrl tune`: the double-loop PI's four gains searched on the closed-loop switched
/// simulator, so that every learned policy is compared with a PI tuned as well as this
/// project can, not only with Table II.
///
/// Objective, summed over every event of every case (a case is a scenario on one plant):
///   IAE (mV s) + settling into +-0.2 % (ms; never = the window's length) + peak deviation (V),
/// plus kInfeasiblePenalty for each event that limit-cycles (ripple above 1.5 x the PWM floor),
/// offsets (|mean error| above 0.05 V), breaks the current rating or, at start-up, overshoots
/// more than a bound, and for each run that collapses or diverges. Gains with any such event are
/// infeasible; the tuner returns the best feasible point it saw, or says that it saw none.
///
/// Optimizer: a global phase (TuneSearch::kGlobal: controlled random search over wide log
/// ranges of every gain; kGrid: a coarse grid of `grid` log-spaced values per gain around the
/// start point), then Nelder-Mead (NLopt LN_NELDERMEAD) in log-gain space from the best point
/// so far, `budget` evaluations in all. Deterministic: the same cases and options (the seed
/// included) give the same gains.

#include <array>
#include <cstdint>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "control/pi.hpp"
#include "eval/scenario.hpp"
#include "sim/plant_sampler.hpp"
#include "sim/simulator.hpp"
#include "util/status.hpp"

namespace buckrl::eval {

inline constexpr double kInfeasiblePenalty = 1000.0;

struct PiCost {
  double cost = 0.0;     ///< The objective (lower is better).
  double penalty = 0.0;  ///< Its infeasibility part; 0 = feasible.
  std::string why;       ///< The first infeasibility, e.g. "paper-900w plant 3: limit cycle".
  bool feasible() const { return penalty == 0.0; }
};

/// The objective for `pi` on `cases` (each run with `options`); a start-up overshoot above
/// `startup_overshoot_max_v` (V) is infeasible. O(cases x run).
PiCost pi_cost(const control::PiConfig& pi, const std::vector<Scenario>& cases,
               const sim::SimulatorOptions& options,
               double startup_overshoot_max_v = std::numeric_limits<double>::infinity());

struct TuneProgress {
  int evaluation = 0, budget = 0;
  std::string phase;  ///< "grid" or "nelder-mead"
  double best_cost = 0.0;
  control::PiConfig best;
};

/// How the tuner explores before its local Nelder-Mead: kGlobal, controlled random search
/// with local mutation (NLopt GN_CRS2_LM, seeded: reproducible) over the wide log ranges of
/// kGainRanges, or kGrid, the coarse grid around the start point.
enum class TuneSearch { kGlobal, kGrid };

/// The global search's box per gain (kvp A/V, kvi A/(V s), kcp 1/A, kci 1/(A s)): from 30 x
/// below Table II to well past what the plant's bandwidth allows (a current loop at fs/2).
inline constexpr std::array<std::array<double, 2>, 4> kGainRanges{
    {{0.01, 10.0}, {1.0, 1e4}, {0.003, 1.0}, {1.0, 1e4}}};

struct TuneOptions {
  TuneSearch search = TuneSearch::kGlobal;
  /// kGlobal: the share of the budget the global phase takes; Nelder-Mead polishes after it.
  double global_share = 0.7;
  std::uint64_t seed = 1;  ///< kGlobal: the random search's stream.
  int grid = 3;            ///< kGrid: values per gain in the coarse grid (1 = start point only).
  int budget = 200;        ///< Objective evaluations in all (grid included); >= grid^4.
  double spread = 4;       ///< The grid spans start / spread .. start * spread per gain.
  /// A start-up that overshoots Vref by more than this (V) is infeasible: a fast voltage
  /// integral winds up on the current-limited rise, and the objective alone would trade a
  /// volts-high overshoot for a faster load step.
  double startup_overshoot_max_v = std::numeric_limits<double>::infinity();
  sim::SimulatorOptions sim;
  std::function<void(const TuneProgress&)> progress;  ///< Called after every evaluation.
};
/// Ok when `o` is usable, else an error naming the field and the reason.
Status validate(const TuneOptions& o);

struct TuneResult {
  control::PiConfig best;
  PiCost cost;
  PiCost start_cost;  ///< The start point's objective, for comparison.
  int evaluations = 0;
  bool found_feasible = false;
};

/// The cases `buckrl tune` tunes on.
struct TuningCases {
  std::vector<Scenario> cases;
  std::size_t corners = 0;  ///< How many of them are corners of the plant space.
};

/// `paper` (the paper's scenarios on the nominal plant, paper-900w last), then paper-900w's
/// events on the corners of `space`'s (L, Vin, C) box, then on `plants` plants drawn from
/// `space` around `nominal` with `seed`. The corners matter: the current loop's gain is
/// largest at low L and high Vin, the voltage loop's damping lowest at low C, and a random
/// draw rarely hits them; a fixed range gives one corner value. Deterministic. Throws
/// std::invalid_argument for an empty `paper` or a negative `plants`.
TuningCases tuning_cases(std::vector<Scenario> paper, const sim::PlantParams& nominal,
                         const sim::PlantRanges& space, double vref_v, int plants,
                         std::uint64_t seed);

/// Searches kvp, kvi, kcp, kci from `start` (its limits and period are kept). Blocking; single
/// threaded. Throws std::invalid_argument for bad options or no cases.
TuneResult tune_pi(const control::PiConfig& start, const std::vector<Scenario>& cases,
                   const TuneOptions& options);

}  // namespace buckrl::eval
