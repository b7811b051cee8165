#pragma once
/// Online least-squares estimates of a buck's inductance and capacitance from the samples a
/// digital controller takes once per period: what a model-based controller (toc) needs where
/// the converter is not the model it was designed on.
///
/// Inductance: over a period with duty d (the inductor current not reaching 0) the volt-second
/// balance is L (iL[k+1] - iL[k]) = (d Vin - vo - loss) T with vo the period's mean (the two
/// samples' average) and loss the node's drop below ideal (R iL + node drop), so 1 / L is the
/// least-squares slope of dI on that drive over the periods seen. Steady periods have neither
/// drive nor dI and add nothing; a start-up's or a load step's full-on periods settle it.
///
/// Capacitance: C (vo[k+1] - vo[k]) / T = mean iL - io over a period, the mean iL of the PWM
/// triangle (charge_balance_load_a's, on the inductance estimate). Below a CPL's Vmin (and for
/// any resistive load) io is proportional to vo, so while vo is below `linear_load_below_v`
/// the pair (1 / C, g / C) is the least-squares fit of dvo / T = (mean iL) / C - (g / C) vo:
/// the start-up's rise, whose current changes from 0 to the limit while vo climbs, excites
/// both. Above it the load is not linear in vo and the estimate is left as it is.
///
/// Contract: `reset` before an episode, then `observe` once per period in time order; O(1),
/// no allocation. Not thread-safe.

#include <optional>

#include "control/controller.hpp"

namespace buckrl::control {

struct PlantIdentifierConfig {
  double period_s = 50e-6;            ///< The sample period T (s).
  double linear_load_below_v = 45.0;  ///< Fit C only while vo is below this (V).
  double min_current_a = 0.5;         ///< Periods starting or ending below this iL are skipped.
  double min_drive_v_s = 3 * 50e-6 * 50.0;  ///< Excitation before L counts: sqrt(sum drive^2).
  int min_c_samples = 4;                    ///< Periods in the linear-load window before C counts.
};

class PlantIdentifier {
 public:
  explicit PlantIdentifier(const PlantIdentifierConfig& c = {}) : c_(c) {}
  void reset() { *this = PlantIdentifier(c_); }
  /// The period from `before` to `after` under `duty`, its switch node `loss_v` below ideal;
  /// `model_inductance_h` is the inductance its mean current is computed on when L has no
  /// estimate yet.
  void observe(const Measurement& before, const Measurement& after, double duty, double loss_v,
               double model_inductance_h);
  /// The estimates, once the periods seen excite them enough (H, F); nullopt before.
  std::optional<double> inductance_h() const;
  std::optional<double> capacitance_f() const;

 private:
  PlantIdentifierConfig c_;
  double l_xx_ = 0.0, l_xy_ = 0.0;  // sum drive^2, sum drive dI (V^2 s^2, V s A)
  // The 2x2 normal equations of dvo / T on (mean iL, -vo), and the count of samples.
  double c_aa_ = 0.0, c_ab_ = 0.0, c_bb_ = 0.0, c_ay_ = 0.0, c_by_ = 0.0;
  int c_count_ = 0;
};

}  // namespace buckrl::control
