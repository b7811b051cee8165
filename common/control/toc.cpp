#include "control/toc.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace buckrl::control {

Status validate(const TocConfig& c) {
  for (auto [n, v] : {std::pair{"vref_v", c.vref_v},
                      {"inductance_h", c.inductance_h},
                      {"capacitance_f", c.capacitance_f},
                      {"sample_period_s", c.sample_period_s},
                      {"handover_v", c.handover_v},
                      {"handover_a", c.handover_a},
                      {"takeover_v", c.takeover_v},
                      {"takeover_a", c.takeover_a}})
    if (!(v > 0.0) || !std::isfinite(v))
      return Status::error(fmt::format("{} must be > 0 (got {})", n, v));
  for (auto [n, v] : {std::pair{"landing_margin_v", c.landing_margin_v},
                      {"startup_margin_v", c.startup_margin_v}})
    if (!(v >= 0.0 && v < c.takeover_v))
      return Status::error(fmt::format("{} must be in [0, takeover_v) (got {})", n, v));
  if (!(c.series_resistance_ohm >= 0.0) || !(c.node_drop_v >= 0.0) ||
      !std::isfinite(c.series_resistance_ohm) || !std::isfinite(c.node_drop_v))
    return Status::error("series_resistance_ohm and node_drop_v must be >= 0 and finite");
  if (c.delay_periods != 0 && c.delay_periods != 1)
    return Status::error(fmt::format("delay_periods must be 0 or 1 (got {})", c.delay_periods));
  if (!(c.load_gain > 0.0 && c.load_gain <= 1.0))
    return Status::error(fmt::format("load_gain must be in (0, 1] (got {})", c.load_gain));
  if (!(c.takeover_v > c.handover_v))
    return Status::error(
        fmt::format("takeover_v ({}) must exceed handover_v ({})", c.takeover_v, c.handover_v));
  if (Status e = validate_current_limits(c.current_min_a, c.current_max_a); !e.ok()) return e;
  if (Status e = validate(c.pi); !e.ok()) return e.prefixed("pi");
  return {};
}

StatePoint natural_trajectory(const TocConfig& c, StatePoint x, bool on, double h_s, double io_a,
                              double vin_v) {
  // A rotation about (io, node voltage) at w = 1 / sqrt(LC) with impedance Z = sqrt(L / C).
  const double w = 1.0 / std::sqrt(c.inductance_h * c.capacitance_f);
  const double z = std::sqrt(c.inductance_h / c.capacitance_f);
  const double node = (on ? vin_v : 0.0) - c.series_resistance_ohm * x.il_a - c.node_drop_v;
  const double dx = x.il_a - io_a, dy = x.vo_v - node;
  const double cs = std::cos(w * h_s), sn = std::sin(w * h_s);
  return {io_a + dx * cs - dy / z * sn, node + dy * cs + z * dx * sn};
}

StatePoint period_map(const TocConfig& c, StatePoint x, double duty, double io_a, double vin_v) {
  const double t = c.sample_period_s;
  const StatePoint edge = natural_trajectory(c, x, true, duty * t, io_a, vin_v);
  return natural_trajectory(c, edge, false, (1.0 - duty) * t, io_a, vin_v);
}

double switching_surface_v(const TocConfig& c, StatePoint x, double it_a, double vin_v,
                           double target_v) {
  // The ellipses through the target are centred on the node voltages at it: both sit
  // R it + node_drop below the ideal ones.
  const double k = c.inductance_h / c.capacitance_f, di = x.il_a - it_a;
  const double drop = c.series_resistance_ohm * it_a + c.node_drop_v;
  if (di >= 0.0) {
    const double v = x.vo_v + drop;
    return std::sqrt(v * v + k * di * di) - (target_v + drop);
  }
  const double node = vin_v - drop, dv = node - x.vo_v;
  return node - std::sqrt(dv * dv + k * di * di) - target_v;
}

TimeOptimalController::TimeOptimalController(const TocConfig& c, std::string name)
    : c_(c),
      model_(c),
      identifier_(PlantIdentifierConfig{.period_s = c.sample_period_s}),
      name_(std::move(name)),
      pi_(c.pi, name_ + "-pi") {
  if (Status e = validate(c); !e.ok()) throw std::invalid_argument("toc: " + e.message());
}

void TimeOptimalController::reset() {
  pi_.reset();
  model_ = c_;
  identifier_.reset();
  started_up_ = false;
  first_ = true;
  pi_active_ = false;
  out_prev_ = out_prev2_ = 0.0;
  power_w_ = target_a_ = target_at_handover_a_ = margin_v_ = 0.0;
}

double TimeOptimalController::load_current_at(double vo_v) const {
  // A CPL's current at vo; below a few volts (start-up) no load is assumed to draw.
  return vo_v > 1.0 ? power_w_ / vo_v : 0.0;
}

double TimeOptimalController::last_period_duty() const {
  // The one returned then, or the one before under a one-period delay.
  return c_.delay_periods ? out_prev2_ : out_prev_;
}

double TimeOptimalController::last_period_loss_v() const {
  return c_.series_resistance_ohm * prev_.il_a + c_.node_drop_v;
}

void TimeOptimalController::identify(const Measurement& m) {
  if (first_ || !c_.identify) return;
  identifier_.observe(prev_, m, last_period_duty(), last_period_loss_v(), c_.inductance_h);
  // Within a factor 2 of the model: a wild estimate must not steer the surface.
  auto held = [](std::optional<double> x, double model) {
    return x ? std::clamp(*x, 0.5 * model, 2.0 * model) : model;
  };
  model_.inductance_h = held(identifier_.inductance_h(), c_.inductance_h);
  model_.capacitance_f = held(identifier_.capacitance_f(), c_.capacitance_f);
}

void TimeOptimalController::estimate_load(const Measurement& m) {
  if (first_) return;
  // The PWM triangle of the duty the plant applied over the last period: its mean iL, less
  // C dvo / T, fed the load.
  const double io =
      charge_balance_load_a(prev_, m.vo_v, last_period_duty(), model_.inductance_h,
                            model_.capacitance_f, c_.sample_period_s, last_period_loss_v());
  power_w_ += c_.load_gain * (std::max(io, 0.0) * 0.5 * (prev_.vo_v + m.vo_v) - power_w_);
  target_a_ = power_w_ / c_.vref_v;
}

double TimeOptimalController::surface_duty(StatePoint x, double vin_v) const {
  const double io = load_current_at(x.vo_v), t = c_.sample_period_s;
  auto bisect = [](double lo, double hi, auto&& below) {  // the d where below(d) turns false
    for (int k = 0; k < 40; ++k) {
      const double mid = 0.5 * (lo + hi);
      (below(mid) ? lo : hi) = mid;
    }
    return lo;
  };
  // The peak current is at the end of the on-time (iL rises while on, vo < Vin).
  auto peak = [&](double d) { return natural_trajectory(model_, x, true, d * t, io, vin_v).il_a; };
  double hi = 1.0;
  if (peak(1.0) > c_.current_max_a)
    hi = peak(0.0) >= c_.current_max_a
             ? 0.0
             : bisect(0.0, 1.0, [&](double d) { return peak(d) <= c_.current_max_a; });
  auto valley = [&](double d) { return period_map(model_, x, d, io, vin_v).il_a; };
  double lo = 0.0;
  if (valley(0.0) < c_.current_min_a)
    lo = valley(hi) <= c_.current_min_a
             ? hi
             : bisect(0.0, hi, [&](double d) { return valley(d) < c_.current_min_a; });
  const double target_v = x.vo_v < c_.vref_v ? landing_target_v() : c_.vref_v;
  auto g = [&](double d) {
    return switching_surface_v(model_, period_map(model_, x, d, io, vin_v), target_a_, vin_v,
                               target_v);
  };
  if (g(hi) <= 0.0) return hi;
  if (g(lo) >= 0.0) return lo;
  return bisect(lo, hi, [&](double d) { return g(d) < 0.0; });
}

void TimeOptimalController::update_margin(double vo_v) {
  // Armed by every approach from beyond takeover_v below Vref; let go near the low target, so
  // a regime in which toc keeps the converter (no hand-over) ends on Vref, not below it, and
  // while the PI has it: a margin wider than handover_v would else outlast the PI's return
  // to Vref and hold toc's next landing from above that far low.
  constexpr double kDecayPeriods = 80.0;  // 4 ms at 20 kHz: 0.9 mV a period
  if (vo_v < c_.vref_v - c_.takeover_v)
    margin_v_ =
        started_up_ ? c_.landing_margin_v : std::max(c_.landing_margin_v, c_.startup_margin_v);
  else if (pi_active_ || std::fabs(vo_v - landing_target_v()) < c_.handover_v)
    margin_v_ = std::max(0.0, margin_v_ - c_.landing_margin_v / kDecayPeriods);
}

double TimeOptimalController::update(const Measurement& m) {
  identify(m);
  estimate_load(m);
  // The state at the start of the period this duty applies to.
  StatePoint x{m.il_a, m.vo_v};
  if (c_.delay_periods) x = period_map(model_, x, out_prev_, load_current_at(m.vo_v), m.vin_v);
  update_margin(x.vo_v);
  const double t = c_.sample_period_s;
  const double drop = c_.series_resistance_ohm * target_a_ + c_.node_drop_v;
  const double ripple_a = (m.vin_v - drop - c_.vref_v) * ((c_.vref_v + drop) / m.vin_v) * t /
                          model_.inductance_h;  // the steady dI
  const double valley_a = target_a_ - 0.5 * ripple_a;
  if (pi_active_ && (std::fabs(x.vo_v - c_.vref_v) > c_.takeover_v ||
                     std::fabs(target_a_ - target_at_handover_a_) > c_.takeover_a))
    pi_active_ = false;
  double duty;
  if (pi_active_) {
    duty = pi_.update(m);
  } else {
    duty = surface_duty(x, m.vin_v);
    // Near the target the surface aims at (Vref, or the landing margin below it).
    if (std::fabs(x.vo_v - landing_target_v()) < c_.handover_v &&
        std::fabs(x.il_a - valley_a) < c_.handover_a) {
      pi_active_ = true;
      target_at_handover_a_ = target_a_;
      // Preset on the state this duty starts from (under a delay, the one predicted a period
      // on: the sample would be stale), so the PI's next update moves on from this duty.
      if (c_.startup_ramp && !started_up_)
        pi_.preset_ramped({m.time_s, x.vo_v, x.il_a, m.vin_v}, valley_a, duty, x.vo_v);
      else
        pi_.preset({m.time_s, x.vo_v, x.il_a, m.vin_v}, valley_a, duty);
      started_up_ = true;
    }
  }
  record(m, duty);
  return duty;
}

void TimeOptimalController::record(const Measurement& m, double duty) {
  first_ = false;
  prev_ = m;
  out_prev2_ = out_prev_;
  out_prev_ = duty;
}

void TimeOptimalController::observe(const Measurement& m, double applied_duty) {
  // Another controller may close the start-up: it has ended once vo comes near Vref.
  if (m.vo_v >= c_.vref_v - c_.handover_v) started_up_ = true;
  identify(m);
  estimate_load(m);
  update_margin(m.vo_v);
  record(m, applied_duty);
}

}  // namespace buckrl::control
