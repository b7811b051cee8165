#pragma once
/// The controller interface every voltage controller implements: the PI baseline, open-loop
/// duty, and the learned DQN policy. Sampled measurements in, duty out, once per control period.

#include <memory>
#include <string>

#include "util/status.hpp"

namespace buckrl::control {

/// What a digital controller samples at the start of a control period.
struct Measurement {
  double time_s = 0.0;  ///< Sampling instant (s).
  double vo_v = 0.0;    ///< Output voltage (V).
  double il_a = 0.0;    ///< Inductor current (A), valley value in trailing-edge PWM.
  double vin_v = 0.0;   ///< Input voltage (V).
};

/// Contract: `update` is called exactly once per control period, in time order, after `reset`;
/// it returns the duty in [0, 1] for the period that starts at `m.time_s`. Not thread-safe.
/// The check every current-limited controller makes of its limits: finite, min below max.
/// Ok when they are usable, else an error naming both fields.
Status validate_current_limits(double current_min_a, double current_max_a);

/// The load current (A) over the period from sample `before` to the next one, whose output
/// voltage is `vo_after_v`, from the capacitor's charge balance: the period-mean iL of the PWM
/// triangle `duty` made (rising for duty T from before's iL, falling for the rest, with the
/// switch node `loss_v` below its ideal voltage), less C dvo / T, on the model of
/// `inductance_h` (H), `capacitance_f` (F) and period `period_s` (s). O(1), thread-safe.
double charge_balance_load_a(const Measurement& before, double vo_after_v, double duty,
                             double inductance_h, double capacitance_f, double period_s,
                             double loss_v = 0.0);

class Controller {
 public:
  virtual ~Controller() = default;
  /// Clears internal state (integrators, histories) before an episode.
  virtual void reset() = 0;
  virtual double update(const Measurement& m) = 0;
  /// Short label used in tables and plot legends.
  virtual std::string name() const = 0;
};

}  // namespace buckrl::control
