#include "sim/simulator.hpp"

#include <algorithm>

namespace buckrl::sim {

Simulator::Simulator(const PlantParams& plant, StepSchedule load_w, StepSchedule vin_v,
                     const SimulatorOptions& options)
    : plant_(plant),
      load_w_(std::move(load_w)),
      vin_v_(vin_v.empty() ? StepSchedule(plant.vin_v) : std::move(vin_v)),
      options_(options),
      integrator_(make_integrator(options.integrator, options.integrator_options)) {}

Status Simulator::advance_observed(const SegmentInput& u, double t0, double t1, PlantState& x,
                                   const Observer* observer) {
  const int parts = observer ? std::max(1, options_.observe_per_segment) : 1;
  const double dt = (t1 - t0) / parts;
  for (int i = 0; i < parts; ++i) {
    Status s = integrator_->advance(plant_, u, dt, x);
    if (!s.ok()) return s;
    if (observer) (*observer)(t0 + dt * (i + 1), x, u);
  }
  return {};
}

Status Simulator::step_period(double duty, double& t_s, PlantState& x, const Observer* observer) {
  duty = std::clamp(duty, 0.0, 1.0);
  const double period = period_s();
  const double t_end = t_s + period;
  const double t_edge = t_s + duty * period;
  // Points closer than this are one point: avoids zero-length segments from rounding.
  const double eps = period * 1e-9;
  double a = t_s;
  while (a < t_end - eps) {
    double b = std::min(load_w_.next_change(a, t_end), vin_v_.next_change(a, t_end));
    const bool on = options_.fidelity == Fidelity::kSwitched && a < t_edge - eps;
    if (on && t_edge < b) b = t_edge;
    if (b - a <= eps) {  // a change sits at a; its value already applies from a
      a = b;
      continue;
    }
    SegmentInput u;
    u.mu = options_.fidelity == Fidelity::kSwitched ? (on ? 1.0 : 0.0) : duty;
    u.vin_v = vin_v_.value_at(a);
    u.p_cpl_w = load_w_.value_at(a);
    Status s = advance_observed(u, a, b, x, observer);
    if (!s.ok()) return s;
    a = b;
  }
  t_s = t_end;
  return {};
}

}  // namespace buckrl::sim
