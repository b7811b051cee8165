#pragma once
/// One converter advanced control period by control period, at either fidelity.

#include <functional>
#include <memory>
#include <string_view>

#include "sim/fidelity.hpp"
#include "sim/integrator.hpp"
#include "sim/plant.hpp"
#include "sim/schedule.hpp"

namespace buckrl::sim {

struct SimulatorOptions {
  Fidelity fidelity = Fidelity::kSwitched;
  IntegratorKind integrator = IntegratorKind::kCvode;
  IntegratorOptions integrator_options;
  /// Trace points per segment (1 = segment ends only); 2 catches the ripple's extremes.
  int observe_per_segment = 2;
};

/// Called at each observed point with absolute time, state and the segment's inputs.
using Observer = std::function<void(double t_s, const PlantState&, const SegmentInput&)>;

/// Contract: `step_period` splits [t, t + T) at the switch edge and at every schedule change,
/// restarts the integrator at each split, and advances `t` by exactly one period. Not
/// thread-safe; one instance per thread.
class Simulator {
 public:
  Simulator(const PlantParams& plant, StepSchedule load_w, StepSchedule vin_v,
            const SimulatorOptions& options);

  const PlantParams& plant() const { return plant_; }
  const SimulatorOptions& options() const { return options_; }
  double period_s() const { return plant_.period_s(); }
  double load_w(double t_s) const { return load_w_.value_at(t_s); }
  double vin_v(double t_s) const { return vin_v_.value_at(t_s); }

  /// Advances one period from `t_s` with `duty` in [0, 1] (clamped). `observer` may be null.
  Status step_period(double duty, double& t_s, PlantState& x, const Observer* observer);

 private:
  enum class Phase { kOn, kDead, kOff };
  /// A switched segment's inputs; a dead-time segment takes its diode from the sign of `il_a`.
  SegmentInput switched_input(Phase phase, double il_a, double vin_v, double p_cpl_w) const;
  /// An averaged period's inputs: the node voltage and switch conduction averaged over it.
  SegmentInput averaged_input(double duty, double il_a, double vin_v, double p_cpl_w) const;
  Status advance_observed(const SegmentInput& u, double t0, double t1, PlantState& x,
                          const Observer* observer);

  PlantParams plant_;
  StepSchedule load_w_;
  StepSchedule vin_v_;
  SimulatorOptions options_;
  std::unique_ptr<Integrator> integrator_;
};

}  // namespace buckrl::sim
