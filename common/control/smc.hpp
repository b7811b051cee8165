#pragma once
/// Sliding-mode voltage control with a saturated sliding surface: the nonlinear classical
/// controller of the paper's references, held to the same inductor current limit as the PI.
///
/// On the averaged model C dvo/dt = iL - io, L diL/dt = d Vin - vo, the surface
///   sigma = iL - iref,  iref = clamp(io_hat + C (lambda e + lambda_i integral(e dt)), Imin, Imax),
/// with e = Vref - vo, makes vo converge with time constant 1/lambda while sigma = 0. Its
/// saturation is the current limit: at the clamp the controller holds iL at Imax. The reaching
/// law is discrete: each period's duty moves the next sampled iL by kappa (iref - iL), so
///   d = (vo + kappa L (iref - iL) / T) / Vin, clamped to [0, 1]
/// (kappa = 1 is deadbeat; below 1 it tolerates an inductance error). io_hat is a load-current
/// observer on the capacitor's charge balance over the last period, using the period-mean iL
/// of the PWM triangle, and the integral removes what model error leaves in it. L and C are
/// the nominal ones the controller is designed for; the plant may differ.

#include <string>

#include "control/controller.hpp"
#include "sim/plant.hpp"
#include "util/status.hpp"

namespace buckrl::control {

struct SmcConfig {
  double vref_v = 100.0;
  double inductance_h = 2e-3;      ///< Design (nominal) inductance (H).
  double capacitance_f = 150e-6;   ///< Design (nominal) capacitance (F).
  double sample_period_s = 50e-6;  ///< Control period T (s), one switching period.
  double lambda_per_s = 2500.0;    ///< Surface slope: vo's time constant is 1/lambda (1/s).
  double lambda_i_per_s2 = 1.5e6;  ///< Integral slope (1/s^2): offset-free under model error.
  /// Integrate e only while |e| is below this (V): the integral is there for the small
  /// offset model error leaves, and winding it through a start-up overshoots by volts.
  double integral_band_v = 2.0;
  double kappa = 0.6;           ///< Reaching gain per period, in (0, 1].
  double observer_gain = 0.5;   ///< Load-current observer gain per period, in (0, 1].
  double current_max_a = 20.0;  ///< The current limit (A): saturation of the surface.
  double current_min_a = 0.0;   ///< Lower limit of the current reference (A).
  /// The design values for plant `p` at reference `vref_v`, every gain at its default.
  static SmcConfig for_plant(const sim::PlantParams& p, double vref_v);
};

/// Ok when `c` is usable, else an error naming the field and the reason.
Status validate(const SmcConfig& c);

/// Contract as control::Controller: `update` once per period, in time order, after `reset`;
/// O(1), no allocation. Not thread-safe.
class SlidingModeController final : public Controller {
 public:
  explicit SlidingModeController(const SmcConfig& c, std::string name = "smc");
  void reset() override;
  double update(const Measurement& m) override;
  std::string name() const override { return name_; }
  double current_reference_a() const { return iref_a_; }
  double load_current_estimate_a() const { return io_hat_a_; }

 private:
  SmcConfig c_;
  std::string name_;
  bool first_ = true;
  double vo_prev_v_ = 0.0, il_prev_a_ = 0.0, vin_prev_v_ = 0.0, duty_prev_ = 0.0;
  double io_hat_a_ = 0.0, integral_v_s_ = 0.0, iref_a_ = 0.0;
};

}  // namespace buckrl::control
