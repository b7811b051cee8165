#pragma once
/// Buck converter feeding a constant power load (CPL): eq. (1)-(4) of Cui, Yan, Zhang.
///
/// The plant is a const description (`PlantParams`); its time-varying inputs (switch state or
/// duty, input voltage, CPL power) arrive per integration segment (`SegmentInput`); its state
/// (`PlantState`) is kept apart. The right-hand side is written once as a template so that the
/// scalar integrators (CVODE, ARKODE, RK4) and the batched Eigen kernel share it.

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <limits>
#include <string>

#include "util/enum_names.hpp"
#include "util/status.hpp"

namespace buckrl::sim {

enum class Topology {
  kSynchronous,  ///< Low-side switch: iL may go negative, always continuous conduction.
  kDiode,        ///< Low-side diode: iL clamped at 0, discontinuous conduction possible.
};
inline constexpr std::array<util::EnumName<Topology>, 2> kTopologyNames{
    {{Topology::kSynchronous, "synchronous"}, {Topology::kDiode, "diode"}}};

/// Physical parameters of one converter. All SI units.
struct PlantParams {
  double vin_v = 200.0;           ///< Input voltage (V), nominal; schedules may step it.
  double inductance_h = 2e-3;     ///< L (H).
  double capacitance_f = 150e-6;  ///< C (F).
  double load_resistance_ohm = std::numeric_limits<double>::infinity();  ///< R (ohm); inf = none.
  double inductor_resistance_ohm = 0.0;  ///< Series resistance of L (ohm), its DCR.
  /// On-resistance of a conducting switch (ohm): the high-side switch while on and, in the
  /// synchronous topology, the low-side switch while off. The diode topology's diode has none.
  double switch_resistance_ohm = 0.0;
  /// Synchronous topology only: both switches off after each commanded edge (s), the inductor
  /// current through a body diode (the low-side one for iL >= 0, else the high-side one).
  double dead_time_s = 0.0;
  double body_diode_drop_v = 0.0;  ///< Forward drop of a conducting body diode (V).
  /// Series resistance of C (ohm): the output (and what a sensor reads) is across C and ESR.
  double capacitor_esr_ohm = 0.0;
  /// Below this voltage the CPL acts as the resistor Vmin^2/P (continuous at Vmin), as
  /// Simscape's CPL does; avoids the P/v singularity as v -> 0.
  double cpl_vmin_v = 50.0;
  double switching_frequency_hz = 20e3;  ///< f (Hz); one control period = 1/f.
  Topology topology = Topology::kSynchronous;

  double period_s() const { return 1.0 / switching_frequency_hz; }
};

/// Ok when `p` is physical, else an error naming the field and the reason.
Status validate(const PlantParams& p);

/// Inputs held constant over one integration segment. The switch-node voltage is
/// mu Vin + drive_offset_v; the series resistance is the DCR plus switch_fraction x Ron.
struct SegmentInput {
  double mu = 0.0;       ///< Switch function (0/1 switched) or duty (averaged), in [0, 1].
  double vin_v = 200.0;  ///< Input voltage (V).
  double p_cpl_w = 0.0;  ///< CPL power (W).
  /// Added to mu Vin (V): a body diode's drop in a dead-time segment, its average (averaged).
  double drive_offset_v = 0.0;
  /// Share of the segment a switch conducts (0 in dead time and the diode's off interval).
  double switch_fraction = 1.0;
};

/// Electrical state. `dcm` marks a diode buck whose inductor current sits at zero.
struct PlantState {
  double il_a = 0.0;  ///< Inductor current (A).
  double vc_v = 0.0;  ///< Capacitor voltage (V); the output voltage when ESR is 0.
  bool dcm = false;   ///< Diode topology only: iL frozen at 0 until the inductor voltage > 0.
};

namespace detail {
inline double select(bool c, double a, double b) { return c ? a : b; }
template <class Mask, class A, class B>
auto select(const Mask& c, const A& a, const B& b) {
  return c.select(a, b);
}
inline double pos(double x) { return x > 0.0 ? x : 0.0; }
template <class T>
auto pos(const Eigen::ArrayBase<T>& x) {
  return x.max(0.0);
}
}  // namespace detail

/// CPL current (A) at output voltage `vo_v`: P/v above Vmin, v P / Vmin^2 below (continuous).
/// Negative voltages draw no power (the load's input diode blocks).
template <class T, class P, class V>
auto cpl_current(const T& vo_v, const P& p_cpl_w, const V& vmin_v) {
  using detail::select;
  const auto above = vo_v >= vmin_v;
  return select(above, p_cpl_w / select(above, vo_v, vmin_v),
                detail::pos(vo_v) * p_cpl_w / (vmin_v * vmin_v));
}

/// Capacitor current (A) at capacitor voltage `vc_v`: iL less the R and CPL load currents. The
/// loads are evaluated at vc rather than at the output vc + ESR ic, which is first order in the
/// ESR: the relative error of ic is ESR P / vc^2 (4.5e-3 for 50 mohm at 900 W and 100 V).
template <class T, class W, class U>
auto capacitor_current(const T& il_a, const T& vc_v, const W& p_cpl_w, const U& inv_r,
                       const U& vmin_v) {
  return il_a - vc_v * inv_r - cpl_current(vc_v, p_cpl_w, vmin_v);
}

/// The shared right-hand side of eq. (1) with series resistance, capacitor ESR and optional R
/// load. Works for scalars (double) and Eigen arrays (one lane per environment); with
/// `esr_ohm` 0 it computes eq. (1) exactly as without it.
/// `drive_v` (V) is the switch-node voltage; `inv_l` = 1/L (1/H), `inv_c` = 1/C (1/F),
/// `inv_r` = 1/R (S), `r_ohm` = DCR plus the conducting switch's resistance (ohm). `dvc`
/// carries the capacitor current between the two lines (no temporary for Eigen arrays).
template <class T, class U, class D, class W, class R>
void buck_rhs(const T& il_a, const T& vc_v, const D& drive_v, const W& p_cpl_w, const U& inv_l,
              const U& inv_c, const U& inv_r, const R& r_ohm, const U& vmin_v, const U& esr_ohm,
              T& dil, T& dvc) {
  dvc = capacitor_current(il_a, vc_v, p_cpl_w, inv_r, vmin_v);
  dil = (drive_v - (vc_v + esr_ohm * dvc) - r_ohm * il_a) * inv_l;
  dvc = dvc * inv_c;
}

/// The switch-node voltage in dead time (V): the low-side body diode (-Vf) carries iL >= 0, the
/// high-side one (Vin + Vf) a negative current. For scalars and Eigen arrays alike.
template <class T, class V, class F>
auto dead_time_node_voltage(const T& il_a, const V& vin_v, const F& vf_v) {
  return detail::select(il_a >= 0.0, -vf_v, vin_v + vf_v);
}

/// The switch-node voltage of a segment (V).
inline double drive_voltage(const SegmentInput& u) { return u.mu * u.vin_v + u.drive_offset_v; }
/// The series resistance of the inductor's path in a segment (ohm).
inline double series_resistance(const PlantParams& p, const SegmentInput& u) {
  return p.inductor_resistance_ohm + u.switch_fraction * p.switch_resistance_ohm;
}
/// The output voltage (V) across C and its ESR, what the load sees and a sensor reads.
inline double output_voltage(const PlantParams& p, const PlantState& x, double p_cpl_w) {
  return x.vc_v + p.capacitor_esr_ohm * capacitor_current(x.il_a, x.vc_v, p_cpl_w,
                                                          1.0 / p.load_resistance_ohm,
                                                          p.cpl_vmin_v);
}

/// Scalar convenience over `PlantParams`; in DCM the inductor current derivative is 0.
inline void plant_rhs(const PlantParams& p, const SegmentInput& u, const PlantState& x, double& dil,
                      double& dvc) {
  buck_rhs(x.il_a, x.vc_v, drive_voltage(u), u.p_cpl_w, 1.0 / p.inductance_h, 1.0 / p.capacitance_f,
           1.0 / p.load_resistance_ohm, series_resistance(p, u), p.cpl_vmin_v, p.capacitor_esr_ohm,
           dil, dvc);
  if (x.dcm) dil = 0.0;
}

/// Lumped uncertainties d1 (A/s) and d2 (V/s) of eq. (3)-(4): the true plant's derivatives minus
/// the nominal model's at the same state and control, with each plant's own input voltage and
/// CPL power. Zero when `actual` equals `nominal`.
/// Note: eq. (4) as printed drops the factor v_o of the second d1 term; this is the derivation
/// from eq. (1) and (3): d1 = (Vin/L - Vin0/L0) mu + (1/L0 - 1/L) v_o.
struct Uncertainty {
  double d1_a_per_s = 0.0;
  double d2_v_per_s = 0.0;
};
Uncertainty lumped_uncertainty(const PlantParams& actual, const SegmentInput& actual_input,
                               const PlantParams& nominal, const SegmentInput& nominal_input,
                               const PlantState& x);

}  // namespace buckrl::sim
