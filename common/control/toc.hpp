#pragma once
/// Near-time-optimal control of the buck with a CPL: boundary control on the natural
/// switching surface, with a current limit, a load-current estimate and a bumpless hand-over
/// to a PI near the equilibrium.
///
/// What it follows: boundary control of the buck on its natural switching surface (the
/// natural trajectories of K. K.-S. Leung and H. S.-H. Chung's boundary control with first- and
/// second-order switching surfaces, IEEE, 2004), with the load current from the capacitor's
/// charge balance, as minimum-time digital controllers estimate it. Near Vref the CPL draws
/// about P / Vref, so with a constant load current io the switch-on and switch-off trajectories
/// are ellipses
/// around (io, Vin) and (io, 0) in the (sqrt(L) iL, sqrt(C) vo) plane. The target (it, Vref),
/// it = P / Vref, lies on one off-ellipse (reached from below: iL > it, vo rising) and one
/// on-ellipse (reached from above). The surface g(iL, vo) is vo's extreme on the way to iL = it:
///   iL >= it:  g = sqrt(vo^2 + (L/C)(iL - it)^2) - Vref        (coasting off: its peak)
///   iL <  it:  g = Vin - sqrt((Vin - vo)^2 + (L/C)(it - iL)^2) - Vref  (switched on: its dip)
/// g < 0 lacks energy (switch on), g > 0 has too much (switch off); g is continuous and
/// increases with iL and vo. Each period the duty is the one that puts the state at the period's
/// end on g = 0 (exact ellipses of the nominal model, bisection), within the current limit on
/// the period's peak (at the end of the on-time) and the floor on its valley. So a load step
/// gets full on (or off) from the first sample that sees it, one partial period at the surface,
/// then the other position along it: one switching transition, the fewest the plant allows.
///
/// Load current: the capacitor's charge balance over the last period (the PWM triangle's mean
/// iL from the nominal model, minus C dvo / T) as a power, low-passed. Delay: with
/// delay_periods = 1 the duty applies one period after its sample (an MCU's shadow register):
/// the controller predicts the state at that period's start with the duty already committed.
/// Hand-over: inside handover_v of Vref (of the low target while a landing margin lasts,
/// TocConfig::landing_margin_v) with the valley current within handover_a of the
/// steady valley, the PI takes over with its integrals preset to the present current and duty;
/// toc takes back beyond takeover_v, or when the load estimate moves by takeover_a.
///
/// The model (L, C, the current limit, the delay) is what the controller believes: a scenario's
/// plant may differ. With TocConfig::identify, L and C are fitted online instead
/// (control::PlantIdentifier), starting from the model's. Contract as control::Controller:
/// `update` once per period in time order after `reset`; O(1) (two bisections of 40 steps), no
/// allocation. Not thread-safe.

#include <string>

#include "control/controller.hpp"
#include "control/pi.hpp"
#include "control/plant_identifier.hpp"
#include "util/status.hpp"

namespace buckrl::control {

struct TocConfig {
  double vref_v = 100.0;           ///< Voltage reference (V).
  double inductance_h = 2e-3;      ///< Model inductance (H).
  double capacitance_f = 150e-6;   ///< Model capacitance (F).
  double sample_period_s = 50e-6;  ///< Control and switching period T (s).
  /// The series resistance the model knows, the inductor's DCR plus the conducting switch's
  /// Ron (ohm), and the switch node's average loss (V), e.g. dead time's (Vin + 2 Vf) td f:
  /// the node sits R iL + node_drop_v below the ideal one (iL at the interval's start).
  double series_resistance_ohm = 0.0;
  double node_drop_v = 0.0;
  double current_max_a = 20.0;  ///< Peak inductor current allowed (A).
  double current_min_a = 0.0;   ///< Lowest valley current allowed (A).
  /// The computation delay compensated, in periods: 0 (the duty applies to its own period) or
  /// 1 (to the next one).
  int delay_periods = 0;
  /// Share of each period's charge-balance estimate taken into the load estimate, (0, 1]:
  /// 1 trusts every sample (exact sensors), lower averages sensor noise over 1 / share periods.
  double load_gain = 1.0;
  double handover_v = 0.1;  ///< Hand over to the PI inside this |vo - Vref| (V) ...
  double handover_a = 0.5;  ///< ... with the valley iL within this of the steady valley (A).
  double takeover_v = 1.0;  ///< Take back beyond this |vo - Vref| (V) ...
  double takeover_a = 1.0;  ///< ... or when the load estimate moves this far (A).
  /// Land this far below Vref (V) when coming from below (the start-up, a dip's recovery):
  /// the last partial period's on-time comes at the period's start, before the peak, and
  /// lifts it above the surface's; the PI takes the rest. Armed by each approach from beyond
  /// takeover_v below Vref, it decays to 0 over 80 periods once vo is within handover_v of
  /// that low target, where the hand-over happens too, so toc never holds vo low where it
  /// keeps the converter. 0 = on Vref.
  double landing_margin_v = 0.0;
  /// Estimate L and C online (control::PlantIdentifier: the start-up's rise, every transient's
  /// volt-seconds) and solve the surface, the limits and the load estimate on the estimates,
  /// each held within a factor 2 of the model's, instead of on the model's own.
  bool identify = false;
  /// At the start-up's hand-over (the first since reset, unless `observe` saw vo come within
  /// handover_v of Vref under another controller first) the PI's soft-start reference resumes
  /// at the sampled vo, so the PI closes the landing margin along its soft-start curve, not as
  /// a step (DoubleLoopPi::preset_ramped); later hand-overs preset it on Vref.
  bool startup_ramp = false;
  /// The margin of the start-up's landing (until it ends, as for startup_ramp), when
  /// wider than landing_margin_v (V): the start-up lands from the current limit, a load step's
  /// dip from a few volts, and a margin wide enough for the one costs the other IAE.
  double startup_margin_v = 0.0;
  PiConfig pi;  ///< The PI near the equilibrium (e.g. pi-tuned's gains).
};

/// Ok when `c` is usable, else an error naming the field and the reason.
Status validate(const TocConfig& c);

/// The state (iL A, vo V) after `h_s` seconds of switch position `on` from (il_a, vo_v) with
/// the load current `io_a` held and input `vin_v`, on the nominal model with its losses held
/// at their value at the start: the exact ellipse. O(1), thread-safe.
struct StatePoint {
  double il_a, vo_v;
};
StatePoint natural_trajectory(const TocConfig& c, StatePoint x, bool on, double h_s, double io_a,
                              double vin_v);
/// One period of duty `duty` (on, then off) from `x`. O(1), thread-safe.
StatePoint period_map(const TocConfig& c, StatePoint x, double duty, double io_a, double vin_v);
/// The switching surface g (V) above for target current `it_a` and target voltage
/// `target_v`. O(1), thread-safe.
double switching_surface_v(const TocConfig& c, StatePoint x, double it_a, double vin_v,
                           double target_v);
/// The same with target Vref.
inline double switching_surface_v(const TocConfig& c, StatePoint x, double it_a, double vin_v) {
  return switching_surface_v(c, x, it_a, vin_v, c.vref_v);
}

class TimeOptimalController final : public Controller {
 public:
  /// Throws std::invalid_argument when validate(c) fails.
  explicit TimeOptimalController(const TocConfig& c, std::string name = "toc");
  void reset() override;
  double update(const Measurement& m) override;
  std::string name() const override { return name_; }
  /// The load-current estimate at Vref, P / Vref (A).
  double target_current_a() const { return target_a_; }
  /// Whether the PI has the converter (else the switching surface).
  bool pi_active() const { return pi_active_; }

  // For a supervisor that hands toc some transients (rl::Modulator): between them another
  // controller has the converter, and toc only follows the load. Not thread-safe, O(1).

  /// Instead of `update`, for a period whose duty came from elsewhere: `m` is its sample and
  /// `applied_duty` the duty it was given. Keeps the load estimate, as `update` would.
  void observe(const Measurement& m, double applied_duty);
  /// The next `update` starts on the switching surface, whatever had the converter before.
  void engage() { pi_active_ = false; }
  /// The PI near the equilibrium, preset at the hand-over: a supervisor's law continues
  /// bumplessly from a copy of it.
  const DoubleLoopPi& pi() const { return pi_; }

 private:
  void estimate_load(const Measurement& m);
  /// The duty the plant applied over the period that ended at this sample, and its switch
  /// node's loss below ideal (V), R iL + node drop at that period's start.
  double last_period_duty() const;
  double last_period_loss_v() const;
  /// With TocConfig::identify: the last period into the identifier, its estimates into model_.
  void identify(const Measurement& m);
  /// The duty that ends the period from `x` on the surface, within the current limits.
  double surface_duty(StatePoint x, double vin_v) const;
  double load_current_at(double vo_v) const;
  /// Arms or lets go the landing margin (TocConfig::landing_margin_v) at this period's vo.
  void update_margin(double vo_v);
  /// The voltage a landing from below aims at: Vref less the margin in force (V).
  double landing_target_v() const { return c_.vref_v - margin_v_; }
  void record(const Measurement& m, double duty);

  TocConfig c_;
  TocConfig model_;  // c_ with the identified L and C (c_'s own without identify)
  PlantIdentifier identifier_;
  std::string name_;
  DoubleLoopPi pi_;
  bool first_ = true;
  bool pi_active_ = false;
  bool started_up_ = false;  // since reset: a hand-over, or vo within handover_v of Vref observed
  Measurement prev_{};
  double out_prev_ = 0.0, out_prev2_ = 0.0;  // the duties returned one and two updates ago
  double power_w_ = 0.0;                     // load estimate, as a power (W)
  double target_a_ = 0.0;                    // power_w_ / Vref
  double target_at_handover_a_ = 0.0;
  double margin_v_ = 0.0;  // the landing margin in force (V)
};

}  // namespace buckrl::control
