#include "eval/metrics.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace buckrl::eval {

std::string event_label(const EventMetrics& e) {
  if (e.kind == "startup") return fmt::format("startup 0->{:g}V", e.after);
  if (e.kind == "load") return fmt::format("{:g}->{:g}W @{:g}s", e.before, e.after, e.t_s);
  return fmt::format("Vin {:g}->{:g}V @{:g}s", e.before, e.after, e.t_s);
}

double time_optimal_deviation_v(double di_a, double inductance_h, double capacitance_f,
                                double vin_v, double vo_v) {
  const double slew_v = di_a > 0.0 ? vin_v - vo_v : vo_v;
  return inductance_h * di_a * di_a / (2.0 * capacitance_f * slew_v);
}

double sampling_delay_deviation_v(double di_a, double capacitance_f, double late_s) {
  return std::abs(di_a) * late_s / capacitance_f;
}

double time_optimal_rise_s(const sim::PlantParams& p, double vref_v, double p_cpl_w) {
  const double h = 0.25e-6;
  auto rk4 = [&](sim::PlantState& x, double mu) {
    const sim::SegmentInput u{mu, p.vin_v, p_cpl_w};
    double k1i, k1v, k2i, k2v, k3i, k3v, k4i, k4v;
    sim::plant_rhs(p, u, x, k1i, k1v);
    sim::plant_rhs(p, u, {x.il_a + 0.5 * h * k1i, x.vc_v + 0.5 * h * k1v}, k2i, k2v);
    sim::plant_rhs(p, u, {x.il_a + 0.5 * h * k2i, x.vc_v + 0.5 * h * k2v}, k3i, k3v);
    sim::plant_rhs(p, u, {x.il_a + h * k3i, x.vc_v + h * k3v}, k4i, k4v);
    x.il_a += h / 6 * (k1i + 2 * k2i + 2 * k3i + k4i);
    x.vc_v += h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v);
    if (p.topology == sim::Topology::kDiode) x.il_a = std::max(x.il_a, 0.0);
  };
  // Peak vo, and when it is reached, if the switch opens after `on_steps` steps.
  auto peak_after = [&](long on_steps, double& t_peak) {
    sim::PlantState x;
    for (long k = 0; k < on_steps; ++k) rk4(x, 1.0);
    long k = on_steps;
    double prev = x.vc_v;
    for (; k < on_steps + 400000; ++k) {
      rk4(x, 0.0);
      if (x.vc_v < prev) break;
      prev = x.vc_v;
    }
    t_peak = k * h;
    return prev;
  };
  long lo = 0, hi = 1;
  double t_peak = 0.0;
  while (peak_after(hi, t_peak) < vref_v) {
    lo = hi;
    hi *= 2;
    if (hi > 4'000'000) return std::numeric_limits<double>::infinity();  // never reaches Vref
  }
  while (hi - lo > 1) {
    const long mid = (lo + hi) / 2;
    (peak_after(mid, t_peak) < vref_v ? lo : hi) = mid;
  }
  peak_after(hi, t_peak);
  return t_peak;
}

double sensor_error_floor_v(const sim::AdcChannel& vo, double vref_v) {
  if (vo.ideal()) return 0.0;
  // The reading (1 + g) v + offset equals Vref at v = (Vref - offset) / (1 + g).
  return std::abs(vref_v - (vref_v - vo.offset) / (1.0 + vo.gain_error)) + 0.5 * vo.lsb();
}

double noise_ripple_floor_v(const sim::AdcChannel& vo) {
  // Without noise a quantizer adds no random ripple (a steady reading holds one code: what
  // ripples then is a limit cycle); with noise it dithers and adds LSB^2 / 12 of variance.
  if (vo.noise_rms == 0.0) return 0.0;
  const double lsb = vo.lsb();
  return kNoiseRippleFactor * std::sqrt(vo.noise_rms * vo.noise_rms + lsb * lsb / 12.0);
}

double pwm_ripple_floor_v(const sim::PlantParams& p, double vin_v, double vo_v) {
  const double f = p.switching_frequency_hz;
  const double di = (vin_v - vo_v) * (vo_v / vin_v) / (p.inductance_h * f);
  // C's share and the ESR's (in phase with iL): their sum bounds the output's ripple.
  return di / (8.0 * p.capacitance_f * f) + p.capacitor_esr_ohm * di;
}

namespace {

struct Event {
  std::string kind;
  double t_s, before, after;
};

std::vector<Event> events_of(const Scenario& s) {
  std::vector<Event> ev{{"startup", 0.0, 0.0, s.vref_v}};
  const auto& load = s.load_w.steps();
  for (size_t i = 1; i < load.size(); ++i)
    ev.push_back({"load", load[i].t_s, load[i - 1].value, load[i].value});
  const auto& vin = s.vin_v.steps();
  for (size_t i = 1; i < vin.size(); ++i)
    ev.push_back({"vin", vin[i].t_s, vin[i - 1].value, vin[i].value});
  std::sort(ev.begin(), ev.end(), [](const Event& a, const Event& b) { return a.t_s < b.t_s; });
  return ev;
}

using TraceIt = std::vector<TracePoint>::const_iterator;

// Peak deviation (start-up: overshoot), rise, settling, IAE and peak current over the
// window's points [first, last).
void transient_metrics(const Scenario& s, TraceIt first, TraceIt last, EventMetrics& em) {
  const double vref = s.vref_v;
  const bool startup = em.kind == "startup";
  double peak = 0.0;
  std::optional<double> last_out_1, last_out_02;
  auto peak_il = first;
  for (auto it = first; it != last; ++it) {
    const double err = it->vo_v - vref;
    if (it->il_a > peak_il->il_a) peak_il = it;
    peak = std::max(peak, startup ? err : std::abs(err));
    if (startup && !em.rise_time_s && std::abs(err) <= 0.01 * vref)
      em.rise_time_s = it->t_s - em.t_s;
    if (std::abs(err) > 0.01 * vref) last_out_1 = it->t_s;
    if (std::abs(err) > 0.002 * vref) last_out_02 = it->t_s;
    if (it != first) {
      const auto& a = *(it - 1);
      em.iae_v_s += 0.5 * (std::abs(a.vo_v - vref) + std::abs(err)) * (it->t_s - a.t_s);
    }
  }
  em.peak_deviation_v = std::max(peak, 0.0);
  em.peak_il_a = peak_il->il_a;
  em.il_allowed_a = s.current_max_a + std::max(0.0, peak_il->vin_v - peak_il->vo_v) *
                                          s.plant.period_s() / s.plant.inductance_h;
  em.current_violation = em.peak_il_a > em.il_allowed_a;
  em.peak_deviation_pct = 100.0 * em.peak_deviation_v / vref;
  const double t_last = (last - 1)->t_s;
  em.window_complete = t_last >= em.t_end_s - 1e-9;
  auto settle = [&](const std::optional<double>& out) -> std::optional<double> {
    if (!em.window_complete) return std::nullopt;
    if (!out) return 0.0;
    if (*out >= t_last) return std::nullopt;  // still outside at the end
    return *out - em.t_s;
  };
  em.settling_1pct_s = settle(last_out_1);
  em.settling_0p2pct_s = settle(last_out_02);
}

// Mean error and ripple over the window's last 10 ms (half a shorter window), and the flags.
void steady_metrics(const Scenario& s, TraceIt first, TraceIt last, EventMetrics& em) {
  const double vref = s.vref_v;
  const double window = em.t_end_s - em.t_s;
  const double tail = window < 0.02 ? 0.5 * window : 0.01;
  double sum = 0.0, vmax = -1e300, vmin = 1e300;
  long n = 0;
  for (auto it = first; it != last; ++it) {
    if (it->t_s < em.t_end_s - tail) continue;
    sum += it->vo_v - vref;
    vmax = std::max(vmax, it->vo_v);
    vmin = std::min(vmin, it->vo_v);
    ++n;
  }
  if (n > 0) {
    em.ss_mean_error_v = sum / n;
    em.ss_ripple_pp_v = vmax - vmin;
  }
  em.ripple_floor_v = pwm_ripple_floor_v(s.plant, s.vin_v.value_at(em.t_end_s - 1e-9), vref);
  em.sensor_error_floor_v = sensor_error_floor_v(s.platform.vo, vref);
  em.noise_ripple_floor_v = noise_ripple_floor_v(s.platform.vo);
  em.peak_resolution_v = s.platform.vo.lsb();
  em.fine_band_unresolved =
      em.sensor_error_floor_v + 0.5 * em.noise_ripple_floor_v > 0.002 * std::abs(vref);
  em.limit_cycle =
      em.window_complete &&
      em.ss_ripple_pp_v > kLimitCycleRatio * (em.ripple_floor_v + em.noise_ripple_floor_v);
  em.offset =
      em.window_complete && std::abs(em.ss_mean_error_v) > kOffsetV + em.sensor_error_floor_v;
}

// The time-optimal bounds: the rise time at start-up, the least deviation after a load step.
void bounds(const Scenario& s, EventMetrics& em) {
  const double vref = s.vref_v;
  if (em.kind == "startup") {
    em.rise_bound_s = time_optimal_rise_s(s.plant, vref, s.load_w.value_at(0.0));
    if (em.rise_time_s && *em.rise_bound_s > 0.0)
      em.bound_ratio = *em.rise_time_s / *em.rise_bound_s;
  }
  if (em.kind == "load") {
    const double di = (em.after - em.before) / vref;
    const double vin = s.vin_v.value_at(em.t_s);
    em.bound_v =
        time_optimal_deviation_v(di, s.plant.inductance_h, s.plant.capacitance_f, vin, vref);
    // Sampled once a period, the step is seen up to a period late; a computation delay
    // (platform.delay_periods) holds the old duty for that much longer again.
    const double late_s = s.plant.period_s() * (1.0 + s.platform.delay_periods);
    em.bound_sampled_v =
        *em.bound_v + sampling_delay_deviation_v(di, s.plant.capacitance_f, late_s);
    if (*em.bound_v > 0.0) em.bound_ratio = em.peak_deviation_v / *em.bound_v;
  }
}

}  // namespace

Metrics compute_metrics(const Scenario& s, const RunResult& run) {
  Metrics m;
  m.complete = run.status == RunStatus::kOk;
  const std::vector<Event> ev = events_of(s);
  const auto& tr = run.trace;
  for (size_t e = 0; e < ev.size(); ++e) {
    EventMetrics em;
    em.kind = ev[e].kind;
    em.t_s = ev[e].t_s;
    em.before = em.kind == "startup" ? 0.0 : ev[e].before;
    em.after = ev[e].after;
    em.t_end_s = e + 1 < ev.size() ? ev[e + 1].t_s : s.t_end_s;
    // Points of the window [t_s, t_end_s]; an event at a point belongs to the later window.
    auto first = std::lower_bound(tr.begin(), tr.end(), em.t_s,
                                  [](const TracePoint& p, double t) { return p.t_s < t; });
    auto last = std::upper_bound(tr.begin(), tr.end(), em.t_end_s,
                                 [](double t, const TracePoint& p) { return t < p.t_s; });
    if (first == last) {
      em.reached = false;
      m.events.push_back(em);
      continue;
    }
    transient_metrics(s, first, last, em);
    steady_metrics(s, first, last, em);
    bounds(s, em);
    m.events.push_back(em);
  }
  return m;
}

}  // namespace buckrl::eval
