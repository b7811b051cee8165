#include "eval/runner.hpp"

#include <fmt/format.h>

#include <chrono>
#include <cmath>

#include "sim/platform.hpp"

namespace buckrl::eval {

RunResult run_scenario(const Scenario& s, control::Controller& controller,
                       const sim::SimulatorOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  RunResult r;
  r.controller = controller.name();
  sim::Simulator simulator(s.plant, s.load_w, s.vin_v, options);
  const double period = simulator.period_s();
  const long periods = std::lround(s.t_end_s / period);
  r.trace.reserve(static_cast<size_t>(periods) * 2 * options.observe_per_segment + 1);
  r.samples.reserve(static_cast<size_t>(periods));
  sim::Platform platform(s.platform);
  sim::SensorFilter filter(s.platform);

  sim::PlantState x;
  sim::PlantState x_seen;  // the state at the last observed point: the filters' input so far
  double t_seen = 0.0;
  double duty = 0.0;
  bool bad = false;
  bool was_up = false;
  const sim::Observer observer = [&](double t, const sim::PlantState& st,
                                     const sim::SegmentInput& u) {
    if (bad) return;
    const double vo = sim::output_voltage(s.plant, st, u.p_cpl_w);
    if (!std::isfinite(vo) || !std::isfinite(st.il_a) || std::abs(vo) > 3.0 * u.vin_v ||
        std::abs(st.il_a) > 1e3) {
      bad = true;
      r.status = RunStatus::kDiverged;
      r.message = fmt::format("state left the physical range at t = {:.6f} s", t);
      return;
    }
    if (filter.any()) {  // the segment's signals, from its start (after any jump) to t
      filter.advance({sim::output_voltage(s.plant, x_seen, u.p_cpl_w), x_seen.il_a, u.vin_v},
                     {vo, st.il_a, u.vin_v}, t - t_seen);
      x_seen = st;
      t_seen = t;
    }
    sim::SegmentInput avg = u;
    avg.mu = duty;
    sim::SegmentInput nominal_in = avg;
    nominal_in.vin_v = s.nominal.vin_v;
    if (s.nominal_p_cpl_w) nominal_in.p_cpl_w = *s.nominal_p_cpl_w;
    const sim::Uncertainty d = sim::lumped_uncertainty(s.plant, avg, s.nominal, nominal_in, st);
    r.trace.push_back({t, vo, st.il_a, duty, u.p_cpl_w, u.vin_v, d.d1_a_per_s, d.d2_v_per_s});
    if (vo > s.plant.cpl_vmin_v) was_up = true;
    if (was_up && vo < s.plant.cpl_vmin_v && r.status == RunStatus::kOk) {
      bad = true;
      r.status = RunStatus::kCollapsed;
      r.message = fmt::format("output collapsed below the CPL cut-off {} V at t = {:.6f} s",
                              s.plant.cpl_vmin_v, t);
    }
  };

  controller.reset();
  platform.reset();
  const double vo0 = sim::output_voltage(s.plant, x, s.load_w.value_at(0));
  filter.reset({vo0, x.il_a, s.vin_v.value_at(0)});
  r.trace.push_back({0.0, vo0, x.il_a, 0.0, s.load_w.value_at(0), s.vin_v.value_at(0), 0, 0});
  for (long k = 0; k < periods && !bad; ++k) {
    double t = k * period;  // from the index, so load steps land exactly on period boundaries
    const double vo = sim::output_voltage(s.plant, x, simulator.load_w(t));
    const sim::AdcReading a = platform.read_all(filter.output({vo, x.il_a, simulator.vin_v(t)}));
    const control::Measurement m{t, a.vo_v, a.il_a, a.vin_v};
    const double commanded = controller.update(m);
    if (!std::isfinite(commanded)) {
      r.status = RunStatus::kDiverged;
      r.message = fmt::format("controller returned a non-finite duty at t = {:.6f} s", t);
      break;
    }
    duty = platform.apply(commanded);
    r.samples.push_back({t, m.vo_v, m.il_a, m.vin_v, commanded, duty});
    Status st = simulator.step_period(duty, t, x, &observer);
    if (!st.ok()) {
      r.status = RunStatus::kSolverFailed;
      r.message = st.message();
      break;
    }
  }
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return r;
}

}  // namespace buckrl::eval
