#pragma once
/// Runs one controller on one scenario and records the trajectory.

#include <array>
#include <string>
#include <vector>

#include "control/controller.hpp"
#include "eval/scenario.hpp"
#include "sim/simulator.hpp"
#include "util/enum_names.hpp"

namespace buckrl::eval {

/// One recorded point. Duty is the period's duty; d1, d2 the lumped uncertainties (eq. 4)
/// against the scenario's nominal model, evaluated with the period's duty as mu.
struct TracePoint {
  double t_s, vo_v, il_a, duty, p_cpl_w, vin_v, d1_a_per_s, d2_v_per_s;
};

enum class RunStatus {
  kOk,
  kCollapsed,     ///< Output fell below the CPL cut-off after having risen above it.
  kDiverged,      ///< Non-finite or absurd state (|vo| > 3 Vin or |iL| > 1 kA).
  kSolverFailed,  ///< The integrator reported an error.
};
inline constexpr std::array<util::EnumName<RunStatus>, 4> kRunStatusNames{
    {{RunStatus::kOk, "ok"},
     {RunStatus::kCollapsed, "collapsed"},
     {RunStatus::kDiverged, "diverged"},
     {RunStatus::kSolverFailed, "solver_failed"}}};
inline std::string_view to_string(RunStatus s) { return util::name_of(kRunStatusNames, s); }

/// What the controller was given and what it commanded, once per period: the ADC's readings
/// (the true state is in the trace), its duty, and the duty the PWM applied that period.
struct SamplePoint {
  double t_s, vo_read_v, il_read_a, vin_read_v, duty_commanded, duty_applied;
};

struct RunResult {
  std::string controller;
  RunStatus status = RunStatus::kOk;
  std::string message;               ///< Why the run ended early, empty when it did not.
  std::vector<TracePoint> trace;     ///< Only finite values; ends where the run stopped.
  std::vector<SamplePoint> samples;  ///< One per period run.
  double wall_s = 0.0;               ///< Wall-clock time of the simulation (s).
};

/// Runs `controller` (reset first) from rest (iL = vo = 0) to the scenario's end. The controller
/// samples once per period at its start through the scenario's platform (its ADC); the duty it
/// returns reaches the PWM as the platform says (quantized, delayed; at once and exact on the
/// ideal platform).
RunResult run_scenario(const Scenario& s, control::Controller& controller,
                       const sim::SimulatorOptions& options);

}  // namespace buckrl::eval
