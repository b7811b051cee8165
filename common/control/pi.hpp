#pragma once
/// The double-loop (cascaded) PI of Table II: the voltage PI sets a limited current reference,
/// the current PI sets the duty in [0, 1]; both integrators have clamping anti-windup. An
/// optional soft-start moves the voltage loop's reference from the first sampled vo to Vref
/// along a first-order curve, as a converter's controller ramps its reference at power-up.

#include <limits>
#include <string>

#include "control/controller.hpp"
#include "util/status.hpp"

namespace buckrl::control {

struct PiConfig {
  double kvp = 0.33;               ///< Voltage loop proportional gain (A/V).
  double kvi = 40.0;               ///< Voltage loop integral gain (A/(V s)).
  double kcp = 0.09;               ///< Current loop proportional gain (1/A), unit carrier.
  double kci = 35.0;               ///< Current loop integral gain (1/(A s)).
  double vref_v = 100.0;           ///< Voltage reference (V).
  double current_max_a = 20.0;     ///< Upper limit of the current reference (A).
  double current_min_a = 0.0;      ///< Lower limit of the current reference (A).
  double sample_period_s = 50e-6;  ///< Integration step of the discrete integrators (s).
  /// Soft-start time constant (s): from reset the voltage loop's reference starts at the first
  /// sampled vo (if below Vref) and approaches Vref as 1 - exp(-t / soft_start_s), so the
  /// charging current tapers off instead of ending at once and the voltage integral does not
  /// wind up on the rise. 0 = none: the reference is Vref from the first sample.
  double soft_start_s = 0.0;
};

/// Ok when `c` is usable, else an error naming the field and the reason.
Status validate(const PiConfig& c);

/// The soft-start filter's step per sample: the share of the way to Vref its reference moves
/// each sample_period_s, 1 - exp(-sample_period_s / soft_start_s); 0 without a soft-start. O(1).
double soft_start_step(const PiConfig& c);
/// Within this of Vref (V) the soft-start reference snaps to it, so the steady loop is the
/// plain PI's (an exported controller snaps at the same distance).
inline constexpr double kSoftStartSnapV = 1e-4;

class DoubleLoopPi final : public Controller {
 public:
  explicit DoubleLoopPi(const PiConfig& config, std::string name = "pi");
  void reset() override;
  double update(const Measurement& m) override;
  std::string name() const override { return name_; }
  double current_reference_a() const { return iref_a_; }
  /// One period with the current reference pinned at `iref_a` (clamped to the limits) instead
  /// of the voltage loop's: the current loop alone, for a supervisor that wants the most (or
  /// least) current the clamp allows. The voltage integral tracks so that the next `update`
  /// takes over bumplessly: its current reference resumes at the iL sampled when it runs, not the
  /// one sampled here (one full-on or full-off period moves iL by several amperes, and resuming
  /// from the stale sample drove the law back to full on or off: a 1 V limit cycle at the edge
  /// of a supervisor's band). Returns the duty in [0, 1]. O(1).
  double update_pinned(const Measurement& m, double iref_a);
  /// After update_pinned: the next update resumes its current reference at `current_a` (A,
  /// clamped to the limits) instead of the sampled iL, e.g. at an estimate of the load current,
  /// so that the law neither keeps the current an override built up nor starts from zero. O(1).
  void resume_at(double current_a) { resume_a_ = current_a; }
  /// Sets both integrals so that at sample `m` the law's current reference is `iref_a` and its
  /// duty `duty` (each clamped to its limits): a controller that had the converter hands it
  /// over without a bump; the next update moves on from there by one step. O(1).
  void preset(const Measurement& m, double iref_a, double duty);
  /// The same with the soft-start reference resuming at `reference_v` (V, at most Vref), so
  /// the loop approaches Vref along the soft-start's curve; as preset without a soft-start.
  void preset_ramped(const Measurement& m, double iref_a, double duty, double reference_v);

 private:
  PiConfig c_;
  bool track_on_update_ = false;  // set by update_pinned: the next update resumes
  double resume_a_ = std::numeric_limits<double>::quiet_NaN();  // from this, or iL if NaN
  /// The voltage integral under which the current reference starts at resume_a_ (or iL).
  double resume_integral(const Measurement& m, double ev) const;
  /// The voltage loop's error at sample `m`, after advancing the soft-start reference.
  double voltage_error(const Measurement& m);
  std::string name_;
  double soft_start_gain_ = 0.0;  // per-sample step of the soft-start filter (1)
  double reference_v_ = std::numeric_limits<double>::quiet_NaN();  // NaN until the first sample
  double voltage_integral_a_ = 0.0;  // integral part of the current reference (A)
  double current_integral_ = 0.0;    // integral part of the duty (1)
  double iref_a_ = 0.0;
};

/// Open loop: the same duty every period.
class ConstantDuty final : public Controller {
 public:
  explicit ConstantDuty(double duty);
  void reset() override {}
  double update(const Measurement&) override { return duty_; }
  std::string name() const override;

 private:
  double duty_;
};

}  // namespace buckrl::control
