#pragma once
/// Transient and steady-state metrics per scenario event, each load transient beside the
/// time-optimal bound on its deviation (REFERENCE section 2).

#include <optional>
#include <string>
#include <vector>

#include "eval/runner.hpp"
#include "eval/scenario.hpp"

namespace buckrl::eval {

/// Least possible peak deviation (V) after a CPL current step `di_a` (A): the inductor current
/// slews at most at (Vin - Vo)/L up and Vo/L down, so the capacitor must supply or absorb the
/// difference: L dI^2 / (2 C (Vin - Vo)) for a step up, L dI^2 / (2 C Vo) for a step down.
double time_optimal_deviation_v(double di_a, double inductance_h, double capacitance_f,
                                double vin_v, double vo_v);
/// What a controller whose duty answers the step `late_s` seconds late adds: |dI| late_s / C
/// (V). Event metrics pass (1 + platform.delay_periods) T: sampling plus computation delay.
double sampling_delay_deviation_v(double di_a, double capacitance_f, double late_s);

/// Least time (s) to raise vo from rest to `vref_v` and hold it there: the bang-bang input
/// (switch on, then off so that iL has fallen to the load current exactly as vo reaches Vref),
/// found by bisection on the switching instant with the averaged model of `p` at CPL `p_cpl_w`.
/// No current limit: a real controller with one is slower still.
double time_optimal_rise_s(const sim::PlantParams& p, double vref_v, double p_cpl_w);

struct EventMetrics {
  std::string kind;      ///< "startup", "load" or "vin".
  double t_s = 0.0;      ///< Event time (s).
  double t_end_s = 0.0;  ///< End of the window the metrics cover (next event or horizon).
  double before = 0.0;   ///< Previous value (W for load, V for vin and startup).
  double after = 0.0;
  bool reached = true;          ///< False when the run stopped before this event: no metrics.
  bool window_complete = true;  ///< False when the run stopped inside the window: no steady state.
  double peak_deviation_v = 0.0;  ///< max |vo - Vref| in the window; startup: overshoot >= 0.
  double peak_deviation_pct = 0.0;
  std::optional<double> rise_time_s;        ///< Startup: first entry into +-1 % of Vref.
  std::optional<double> rise_bound_s;       ///< Startup: time-optimal rise time.
  std::optional<double> settling_1pct_s;    ///< Time after the event of the last exit from +-1 %.
  std::optional<double> settling_0p2pct_s;  ///< Same for +-0.2 %; unset if never settled.
  double ss_mean_error_v = 0.0;             ///< Mean of vo - Vref over the window's steady tail.
  double ss_ripple_pp_v = 0.0;              ///< max - min of vo over the steady tail.
  double iae_v_s = 0.0;                     ///< Integral of |vo - Vref| over the window (V s).
  std::optional<double> bound_v;            ///< Time-optimal least peak deviation (load events).
  std::optional<double> bound_sampled_v;    ///< Bound plus the sampling and computation delay.
  std::optional<double> bound_ratio;  ///< peak_deviation_v / bound_v; startup: rise / rise bound.
  double peak_il_a = 0.0;             ///< Largest inductor current in the window (A).
  /// What the rating allows (A): Scenario::current_max_a plus one period's rise at the peak,
  /// (Vin - vo) T / L, since a controller that samples iL just below the limit at a period's
  /// start cannot stop that period's rise.
  double il_allowed_a = 0.0;
  bool current_violation = false;  ///< peak_il_a > il_allowed_a.
  /// Output ripple of pure PWM at Vref on this plant (V): the floor of any controller.
  double ripple_floor_v = 0.0;
  /// The steady error a controller holding its vo reading exactly at Vref leaves on the true
  /// output (V): the vo ADC's gain and offset error and half an LSB. 0 on the ideal platform.
  double sensor_error_floor_v = 0.0;
  /// The ripple the vo ADC's noise (dithering its quantization) brings to the true output
  /// through a loop (V p-p): kNoiseRippleFactor x their rms. 0 without noise.
  double noise_ripple_floor_v = 0.0;
  /// One step of the vo ADC (V): peak deviations closer than this tie, since the controller
  /// reads both as the same code. 0 on the ideal platform.
  double peak_resolution_v = 0.0;
  /// The +-0.2 % band is narrower than the sensor's error floor plus half the noise ripple
  /// floor: whether and when the output settles into it is the sensor's doing, not the
  /// controller's, so comparisons tie on it. False on the ideal platform.
  bool fine_band_unresolved = false;
  /// Steady ripple above kLimitCycleRatio x (the PWM floor + the noise floor).
  bool limit_cycle = false;
  bool offset = false;  ///< |steady mean error| above kOffsetV + the sensor's error floor.
};

/// A steady ripple above this multiple of the PWM floor is a limit cycle, not switching ripple.
inline constexpr double kLimitCycleRatio = 1.5;
/// A steady mean error above this (V) is an offset.
inline constexpr double kOffsetV = 0.05;
/// Peak-to-peak over rms of measurement noise on the true output: about 6 sigma over the
/// steady tail's samples, doubled for the loops' noise peaking near crossover.
inline constexpr double kNoiseRippleFactor = 12.0;

/// EventMetrics::sensor_error_floor_v of a vo channel at reference `vref_v` (V).
double sensor_error_floor_v(const sim::AdcChannel& vo, double vref_v);
/// EventMetrics::noise_ripple_floor_v of a vo channel (V p-p).
double noise_ripple_floor_v(const sim::AdcChannel& vo);

/// Peak-to-peak output ripple of a synchronous buck in CCM at output `vo_v` (V), lossless:
/// dI = (Vin - vo) D / (L f) with D = vo / Vin, dV = dI / (8 C f) + ESR dI (the two add in
/// quadrature phase: their sum bounds it).
double pwm_ripple_floor_v(const sim::PlantParams& p, double vin_v, double vo_v);

struct Metrics {
  std::vector<EventMetrics> events;
  bool complete = true;  ///< False when the run stopped early (metrics cover what ran).
};

/// "startup 0->100V", "300->900W @0.08s", "Vin 200->180V @0.1s".
std::string event_label(const EventMetrics& e);

/// Computes the metrics of `run` on `s`. The steady tail is the last 10 ms of each window, or
/// its second half when the window is shorter than 20 ms.
Metrics compute_metrics(const Scenario& s, const RunResult& run);

}  // namespace buckrl::eval
