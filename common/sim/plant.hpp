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
  double inductor_resistance_ohm = 0.0;  ///< Series resistance of L (ohm).
  /// Below this voltage the CPL acts as the resistor Vmin^2/P (continuous at Vmin), as
  /// Simscape's CPL does; avoids the P/v singularity as v -> 0.
  double cpl_vmin_v = 50.0;
  double switching_frequency_hz = 20e3;  ///< f (Hz); one control period = 1/f.
  Topology topology = Topology::kSynchronous;

  double period_s() const { return 1.0 / switching_frequency_hz; }
};

/// Ok when `p` is physical, else an error naming the field and the reason.
Status validate(const PlantParams& p);

/// Inputs held constant over one integration segment.
struct SegmentInput {
  double mu = 0.0;       ///< Switch function (0/1 switched) or duty (averaged), in [0, 1].
  double vin_v = 200.0;  ///< Input voltage (V).
  double p_cpl_w = 0.0;  ///< CPL power (W).
};

/// Electrical state. `dcm` marks a diode buck whose inductor current sits at zero.
struct PlantState {
  double il_a = 0.0;  ///< Inductor current (A).
  double vo_v = 0.0;  ///< Output (capacitor) voltage (V).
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

/// The shared right-hand side of eq. (1) with inductor series resistance and optional R load.
/// Works for scalars (double) and Eigen arrays (one lane per environment).
/// `drive_v` = mu Vin (V), the switch-node voltage; `inv_l` = 1/L (1/H), `inv_c` = 1/C (1/F),
/// `inv_r` = 1/R (S), `r_l_ohm` = series resistance of L (ohm).
template <class T, class U, class D, class W>
void buck_rhs(const T& il_a, const T& vo_v, const D& drive_v, const W& p_cpl_w, const U& inv_l,
              const U& inv_c, const U& inv_r, const U& r_l_ohm, const U& vmin_v, T& dil, T& dvo) {
  dil = (drive_v - vo_v - r_l_ohm * il_a) * inv_l;
  dvo = (il_a - vo_v * inv_r - cpl_current(vo_v, p_cpl_w, vmin_v)) * inv_c;
}

/// Scalar convenience over `PlantParams`; in DCM the inductor current derivative is 0.
inline void plant_rhs(const PlantParams& p, const SegmentInput& u, const PlantState& x, double& dil,
                      double& dvo) {
  buck_rhs(x.il_a, x.vo_v, u.mu * u.vin_v, u.p_cpl_w, 1.0 / p.inductance_h, 1.0 / p.capacitance_f,
           1.0 / p.load_resistance_ohm, p.inductor_resistance_ohm, p.cpl_vmin_v, dil, dvo);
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
