#pragma once
/// The proof of an export: the generated C, compiled and loaded (CController), drives the
/// simulated converter on a scenario while the C++ policy it came from is fed the same samples
/// (lockstep), so every agent step compares the two choices on identical inputs; the C
/// controller's closed-loop metrics are then compared with the C++ policy's own run.

#include <cstdint>
#include <string>
#include <vector>

#include "codegen/pil_controller.hpp"
#include "eval/compare.hpp"

namespace buckrl::codegen {

struct VariantCheck {
  std::string variant, scenario;
  std::uint64_t steps = 0;     ///< Agent steps in lockstep.
  std::uint64_t same = 0;      ///< Steps where the C and the C++ policy chose the same action.
  double max_duty_diff = 0.0;  ///< Largest |duty C - duty C++| over all periods.
  double first_diff_s = -1.0;  ///< When the duties first differed by more than 1e-4 (-1: never).
  eval::Comparison metrics;    ///< The C controller's run against the C++ policy's.
  std::string driver;          ///< Who drove the plant when not the C controller ("" = it did).
  /// pil- variants: periods run, and those whose duty equals the same C compiled for this host
  /// bit for bit (the same source on two instruction sets).
  std::uint64_t periods = 0, same_duty_as_host = 0;
  /// pil- variants: what the emulated Cortex-M4F measured over the run.
  InstructionStats instructions;
  StackUse stack;
  /// Agent steps whose action decided the duty (rl::DqnPolicy::last_action_decided), and how
  /// many of them the C controller chose as the C++ policy did. Elsewhere every action gives the
  /// law's duty, and a critic whose Q-values tie there may pick either in float32.
  std::uint64_t decided_steps = 0, same_decided = 0;
  double agreement() const { return steps ? static_cast<double>(same) / steps : 0.0; }
  double decided_agreement() const {
    return decided_steps ? static_cast<double>(same_decided) / decided_steps : 1.0;
  }
  /// Every metric tied within the verdict's tolerances and both runs complete.
  bool metrics_equal() const {
    return metrics.complete && metrics.wins == 0 && metrics.losses == 0;
  }
};

/// Checks `variants` (make_exported's names: f32, q15, pil-f32, pil-q15) of the export in `dir` of
/// checkpoint `ckpt` on `scenarios` (switched model, CVODE). With `driver` a baseline spec
/// (eval::make_baseline, e.g. "pi") that controller drives the plant instead and both policies only
/// choose on its samples: the pipelines compared on a regulated trajectory whatever the policy does
/// (then no metrics). Throws what CController, the policy loader and make_baseline throw. Blocks
/// for the runs (about a second per scenario and variant).
std::vector<VariantCheck> verify_export(const std::string& ckpt, const std::string& dir,
                                        const std::vector<std::string>& scenarios,
                                        const std::vector<std::string>& variants = {"f32", "q15"},
                                        const std::string& driver = "");

/// One line per check: agreement, and "metrics equal" or every metric that differs with both
/// values and the difference.
std::string format_checks(const std::vector<VariantCheck>& checks);

}  // namespace buckrl::codegen
