#include "sim/simulator.hpp"

#include <algorithm>
#include <array>
#include <utility>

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

namespace {

/// Dead time applies only around the two edges of a period that switches (0 < d < 1) in the
/// synchronous topology; it takes its time from the start of the on and of the off interval.
double dead_time(const PlantParams& p, double duty) {
  const bool edges = duty > 0.0 && duty < 1.0 && p.topology == Topology::kSynchronous;
  return edges ? p.dead_time_s : 0.0;
}

}  // namespace

SegmentInput Simulator::switched_input(Phase phase, double il_a, double vin_v,
                                       double p_cpl_w) const {
  SegmentInput u;
  u.vin_v = vin_v;
  u.p_cpl_w = p_cpl_w;
  if (phase == Phase::kOn) {
    u.mu = 1.0;
  } else if (phase == Phase::kDead) {
    u.drive_offset_v = dead_time_node_voltage(il_a, vin_v, plant_.body_diode_drop_v);
    u.switch_fraction = 0.0;
  } else {
    u.switch_fraction = plant_.topology == Topology::kDiode ? 0.0 : 1.0;
  }
  return u;
}

SegmentInput Simulator::averaged_input(double duty, double il_a, double vin_v,
                                       double p_cpl_w) const {
  const double period = period_s();
  const double td = dead_time(plant_, duty);
  const double dead_s = std::min(td, duty * period) + std::min(td, (1.0 - duty) * period);
  SegmentInput u;
  u.vin_v = vin_v;
  u.p_cpl_w = p_cpl_w;
  u.mu = duty;
  if (dead_s > 0.0) {  // the period's average node voltage and switch conduction
    u.mu = duty - std::min(td, duty * period) / period;
    u.drive_offset_v =
        dead_time_node_voltage(il_a, vin_v, plant_.body_diode_drop_v) * dead_s / period;
    u.switch_fraction = 1.0 - dead_s / period;
  }
  if (plant_.topology == Topology::kDiode) u.switch_fraction = duty;
  return u;
}

Status Simulator::step_period(double duty, double& t_s, PlantState& x, const Observer* observer) {
  duty = std::clamp(duty, 0.0, 1.0);
  const double period = period_s();
  const double t_end = t_s + period;
  const double t_edge = t_s + duty * period;
  const double td = dead_time(plant_, duty);
  // The period's phases, each to its end: dead, on, dead, off (zero-length ones are skipped).
  const std::array<std::pair<double, Phase>, 4> phases{
      {{std::min(t_s + td, t_edge), Phase::kDead},
       {t_edge, Phase::kOn},
       {std::min(t_edge + td, t_end), Phase::kDead},
       {t_end, Phase::kOff}}};
  const bool switched = options_.fidelity == Fidelity::kSwitched;
  // Points closer than this are one point: avoids zero-length segments from rounding.
  const double eps = period * 1e-9;
  double a = t_s;
  while (a < t_end - eps) {
    double b = std::min(load_w_.next_change(a, t_end), vin_v_.next_change(a, t_end));
    std::size_t k = 0;
    while (switched && a >= phases[k].first - eps) ++k;  // the phase a lies in
    if (switched && phases[k].first < b) b = phases[k].first;
    if (b - a <= eps) {  // a change sits at a; its value already applies from a
      a = b;
      continue;
    }
    const SegmentInput u =
        switched ? switched_input(phases[k].second, x.il_a, vin_v_.value_at(a), load_w_.value_at(a))
                 : averaged_input(duty, x.il_a, vin_v_.value_at(a), load_w_.value_at(a));
    Status s = advance_observed(u, a, b, x, observer);
    if (!s.ok()) return s;
    a = b;
  }
  t_s = t_end;
  return {};
}

}  // namespace buckrl::sim
