#pragma once
/// The paper's MDP for the buck converter: observation (eq. 11), carrier-tuning or duty-level
/// actions, reward (eq. 12) and termination.

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "control/controller.hpp"
#include "control/pi.hpp"
#include "control/toc.hpp"
#include "util/enum_names.hpp"
#include "util/status.hpp"

namespace buckrl::rl {

/// Observation features. The paper's set (eq. 11) is the first six; the rest are optional.
enum class Feature {
  kVo,         ///< vo / vo_scale
  kVoDelay,    ///< vo one agent step ago / vo_scale
  kDvoDt,      ///< d vo / dt (backward difference over one agent step) / dvdt_scale
  kE,          ///< e = vo - Vref, / e_scale, clipped to +-e_clip
  kEDelay,     ///< e one agent step ago, same scaling
  kDeDt,       ///< d e / dt / dvdt_scale (equals d vo / dt for a constant reference)
  kIl,         ///< iL / il_scale
  kEIntegral,  ///< integral of e dt / e_int_scale, clipped to +-e_clip
  kPrevDuty,   ///< duty applied in the last step, in [0, 1]
};
inline constexpr std::array<util::EnumName<Feature>, 9> kFeatureNames{
    {{Feature::kVo, "vo"},
     {Feature::kVoDelay, "vo_delay"},
     {Feature::kDvoDt, "dvo_dt"},
     {Feature::kE, "e"},
     {Feature::kEDelay, "e_delay"},
     {Feature::kDeDt, "de_dt"},
     {Feature::kIl, "il"},
     {Feature::kEIntegral, "e_integral"},
     {Feature::kPrevDuty, "prev_duty"}}};
inline std::string_view to_string(Feature f) { return util::name_of(kFeatureNames, f); }

struct ObservationConfig {
  std::vector<Feature> features{Feature::kVo, Feature::kVoDelay, Feature::kDvoDt,
                                Feature::kE,  Feature::kEDelay,  Feature::kDeDt};
  double vref_v = 100.0;
  double vo_scale_v = 100.0;
  double e_scale_v = 5.0;
  double e_clip = 10.0;  ///< Clip of scaled e and its integral.
  double dvdt_scale_v_per_s = 2e4;
  double il_scale_a = 10.0;
  double e_int_scale_v_s = 1e-3;
};
Status validate(const ObservationConfig& c);

/// Builds observations from sampled measurements; keeps the one-step history it needs.
/// Contract: `reset` before an episode, then `observe` once per agent step in time order.
class ObservationBuilder {
 public:
  explicit ObservationBuilder(const ObservationConfig& c) : c_(c) {}
  int dim() const { return static_cast<int>(c_.features.size()); }
  void reset(const control::Measurement& first);
  /// Writes dim() floats to `out`. `dt_s` is the agent sample time; `prev_duty` the last duty.
  void observe(const control::Measurement& m, double dt_s, double prev_duty, float* out);

 private:
  ObservationConfig c_;
  double vo_prev_ = 0.0, e_int_ = 0.0;
  bool first_ = true;
};

/// Discrete actions, each a duty in [0, 1] with the features the paper critic's action path
/// sees. Carrier mode: a carrier rising linearly from c_lo = xi - zeta/2 to c_hi = xi + zeta/2
/// over a period, compared with a fixed modulating level m (on while m > carrier):
///   d = clamp((m - c_lo) / (c_hi - c_lo), 0, 1) = clamp(1/2 + (m - xi) / zeta, 0, 1).
/// xi shifts the carrier's level, zeta scales its amplitude (the paper's (xi, zeta) pairs);
/// the carrier is changed only at period boundaries. Duty mode: the duties themselves.
///
/// The paper leaves open what the carrier is compared with. With `signal = kConstant` m is the
/// fixed level `modulation` and every action is one fixed duty. With `signal = kFeedback` m is
/// a modulating signal built from the sampled error e = vo - Vref, as in any analog PWM stage:
///   m = modulation - (kp e + kd de/dt + ki integral(e dt)),
/// so each action is a continuous control law (level xi, gain 1/zeta) and the policy chooses
/// among laws: a discrete duty grid cannot reach the PWM ripple floor against a CPL, which
/// makes the converter open-loop unstable (README "Static performance").
struct ActionConfig {
  enum class Mode { kCarrier, kDuty } mode = Mode::kCarrier;
  /// kCascade: m is the duty of a double-loop PI (`cascade`, current-limited by its own clamp),
  /// so the law action (xi = modulation, zeta = 1) is that classical controller itself and
  /// the policy decides when to leave it for full on or full off.
  enum class Signal { kConstant, kFeedback, kCascade } signal = Signal::kConstant;
  /// Cascade: the PI's gains and current clamp; Vref and its sample period come from the run.
  control::PiConfig cascade;
  /// Cascade: while |vo - Vref| is below this (V), every action applies the law, so the steady
  /// state is the classical controller's and the policy acts only in large transients. 0 = off.
  double law_band_v = 0.0;
  /// Cascade: the law also applies from reset until vo first reaches Vref and has then stayed
  /// inside law_band_v for `law_settle_s` (the start-up, a converter's soft-start), so the
  /// policy acts only on later transients.
  bool law_at_startup = false;
  /// Cascade: how long (s) vo must stay inside the band before the policy may act again, after
  /// the start-up (law_at_startup; counted from first reaching Vref) and after every excursion
  /// the policy acted on (counted from vo's return to the band). 0 = the start-up ends on
  /// reaching Vref, and the policy may act whenever vo is outside the band.
  double law_settle_s = 0.0;
  /// Cascade: the nominal output capacitance (F) with which the law, taking over after full on
  /// or full off, estimates the load current from the last two samples,
  /// i_o = (iL[k-1] + iL[k]) / 2 - C (vo[k] - vo[k-1]) / T (exact for the straight current
  /// ramp of a full-on or full-off period, up to the capacitance's spread), and resumes its
  /// current reference there. 0 = resume at the sampled iL.
  double cascade_capacitance_f = 0.0;
  /// Cascade: full on applies only below Vref and full off only above it; otherwise the law.
  /// Keeps a policy that has not learned a corner of the plant space from holding vo volts
  /// away with the wrong override (seen at Vin 164 V: full off at 93 V, 7 V low for good).
  bool override_toward_vref = false;
  /// Cascade: one override per excursion. Once the law has run in an excursion (chosen, or an
  /// override refused), no action overrides it again until vo is back in the band. Under one
  /// period of computation delay a second full on, decided on a sample taken before the first
  /// had shown its effect, drove iL 4 A past the load, and the law's recovery from it dipped
  /// 3.8 V on a 200 W step (2.95 V the law alone). Needs law_band_v > 0 (the band ends it).
  bool override_once_per_excursion = false;
  /// Cascade: one more action, after the carrier grid, that hands the excursion to
  /// near-time-optimal control (control::TimeOptimalController on the model `toc`) until toc
  /// hands over to the law near the equilibrium, bumplessly (its PI is the law's `cascade`).
  /// Like the overrides it acts only where they may (outside the band, after the start-up).
  bool toc_action = false;
  /// toc_action: the model toc believes (L, C, current limits, delay, bands); Vref, the sample
  /// period and the PI come from the run and `cascade`.
  control::TocConfig toc;
  /// toc_action: while toc has an excursion, any other action takes it back at once (that
  /// period runs the law or the override chosen), so the policy decides period by period how
  /// long toc keeps it. False: toc keeps it until its own hand-over, whatever the action.
  bool toc_take_back = false;
  std::vector<double> duties;  ///< Duty mode.
  std::vector<double> xi;      ///< Carrier levels (carrier mode).
  std::vector<double> zeta;    ///< Carrier amplitudes > 0 (carrier mode).
  double modulation = 0.5;     ///< Modulating level m (constant part).
  double kp_per_v = 0.02;      ///< Feedback: proportional gain on e (1/V).
  double kd_s_per_v = 1e-5;    ///< Feedback: derivative gain on de/dt (s/V).
  double ki_per_v_s = 10.0;    ///< Feedback: integral gain (1/(V s)).
  /// Feedback: e is integrated only while |e| < this (V): conditional integration, so large
  /// transients, which the policy handles with saturating carriers, do not wind it up.
  /// Wide enough that the proportional offset of any plant in the randomized space lies
  /// inside it, or the integral never starts.
  double integral_band_v = 20.0;
  double integral_limit = 1.0;  ///< Feedback: |ki integral| is clamped to this (duty).
  /// Pulse skipping: a period that starts with iL at or above this (A) gets duty 0, whatever
  /// the action; the hardware current limit every converter has. 0 = none (the paper).
  double current_limit_a = 0.0;
  /// The paper's carrier grid (9 levels x 2 amplitudes; the duties it gives: mdp.cpp).
  static ActionConfig paper_carrier();
  static ActionConfig authors_duties();  ///< 0.44:0.01:0.55
};
inline constexpr std::array<util::EnumName<ActionConfig::Mode>, 2> kActionModeNames{
    {{ActionConfig::Mode::kCarrier, "carrier"}, {ActionConfig::Mode::kDuty, "duty"}}};
inline constexpr std::array<util::EnumName<ActionConfig::Signal>, 3> kSignalNames{
    {{ActionConfig::Signal::kConstant, "constant"},
     {ActionConfig::Signal::kFeedback, "feedback"},
     {ActionConfig::Signal::kCascade, "cascade"}}};
Status validate(const ActionConfig& c);

class ActionSpace {
 public:
  explicit ActionSpace(const ActionConfig& c);
  int size() const { return static_cast<int>(duty_.size()); }
  /// The duty of action `a` at the constant modulating level.
  double duty(int a) const { return duty_[a]; }
  /// The duty of action `a` for modulating level `m` (duty mode: m is ignored). O(1).
  double duty(int a, double m) const;
  bool feedback() const { return carrier_ && config_.signal == ActionConfig::Signal::kFeedback; }
  const ActionConfig& config() const { return config_; }
  /// num_actions x feature_dim: (xi, zeta) per action in carrier mode, the duty in duty mode.
  const Eigen::MatrixXf& features() const { return features_; }
  int feature_dim() const { return static_cast<int>(features_.cols()); }
  /// The action whose duty is closest to `d`.
  int nearest(double d) const;
  /// Whether action `a` hands the excursion to toc (ActionConfig::toc_action). O(1).
  bool delegates(int a) const { return a == toc_index_; }
  /// The action that applies the cascade law itself (xi = 1/2, zeta = 1, so d = m), or -1
  /// outside the cascade signal or when the grid has none: what a policy supervises. O(1).
  int law_action() const { return law_index_; }
  /// The toc action (ActionConfig::toc_action), or -1. O(1).
  int toc_action() const { return toc_index_; }

 private:
  std::vector<double> duty_;
  std::vector<double> xi_, zeta_;  // per action, carrier mode
  bool carrier_ = false;
  int toc_index_ = -1;  // the toc action, or -1
  int law_index_ = -1;  // the cascade law's action, or -1
  ActionConfig config_;
  Eigen::MatrixXf features_;
};

/// The modulating signal m of ActionConfig, one per converter: keeps the previous error and
/// the integral. Contract: `reset` at an episode's start with the first sample, then `level`
/// once per agent step in time order, before the step's duty is applied. O(1), no allocation.
class Modulator {
 public:
  /// `agent_dt_s` is the agent sample time (s), the cascade PI's sample period.
  Modulator(const ActionConfig& c, double vref_v, double agent_dt_s = 50e-6);
  void reset(double vo_v);
  /// The level m for the agent step that starts with sample `m`; `dt_s` is the agent sample
  /// time (s). Constant signal: `modulation`. Feedback reads only vo; cascade vo, iL and Vin.
  double level(const control::Measurement& m, double dt_s);
  /// The same from vo alone, for the signals that read nothing else (not cascade).
  double level(double vo_v, double dt_s) { return level({0.0, vo_v, 0.0, 0.0}, dt_s); }
  /// `duty`, or 0 when the period's sampled inductor current `il_a` (A) is at the limit. In
  /// cascade mode the law's own duty passes unchanged: its PI clamps the current itself.
  double limit_current(double duty, double il_a) const {
    return current_limit_a_ > 0.0 && il_a >= current_limit_a_ ? 0.0 : duty;
  }
  /// The duty the period gets when the chosen action's duty is `duty` and the period started
  /// with sample `m` (after `level`). Cascade mode: the law's duty inside `law_band_v` and
  /// while the law holds (the start-up, and settling after an excursion: `law_settle_s`);
  /// otherwise an action above the law's duty runs the PI's current loop with the reference
  /// pinned at its upper clamp, one below it at the lower clamp
  /// (control::DoubleLoopPi::update_pinned): full on and full off within the same current
  /// limit, and bumpless when the law takes over. Other signals: limit_current. O(1).
  double finish(double duty, const control::Measurement& m) { return finish(duty, m, false); }
  /// The same, for an action that hands the excursion to toc when `delegate` (ActionSpace::
  /// delegates): where an override may act, toc takes the converter from this period until it
  /// hands over to the law; it may keep it inside the band. While toc has it, every action
  /// gives toc's duty (law_forced), or with toc_take_back any other action takes it back.
  /// O(1) while toc is idle; O(toc's bisections) while it acts.
  double finish(double duty, const control::Measurement& m, bool delegate);
  /// Whether the last `finish` ran an override (full on or full off) instead of the law. O(1).
  bool overrode() const { return overrode_; }
  /// Whether the last `finish` applied the law whatever the action (inside the band, while the
  /// law holds, or after the excursion's one override): then every action gives one duty, and
  /// which of them a critic prefers decides nothing. False outside cascade mode. O(1).
  bool law_forced() const { return forced_; }

 private:
  double modulation_, kp_, kd_, ki_, band_v_, limit_, vref_v_, current_limit_a_, law_band_v_;
  bool feedback_;
  double e_prev_v_ = 0.0, integral_v_s_ = 0.0;
  // The law action's duty is 1/2 + (m - 1/2), which may differ from m in the last bit.
  bool is_law(double duty) const { return std::abs(duty - level_) <= 1e-12; }
  double level_ = 0.0;  // the last level returned
  bool law_at_startup_ = false;
  bool holding_ = false;    // the law applies whatever the action: start-up, or settling again
  bool reached_ = false;    // vo has reached Vref since reset
  bool excursion_ = false;  // the policy has overridden since vo last was in the band
  double law_settle_s_ = 0.0, agent_dt_s_ = 0.0, settled_s_ = 0.0;  // time in band while holding
  double capacitance_f_ = 0.0;
  bool toward_vref_ = false;
  bool once_ = false;                         // override_once_per_excursion
  bool handed_back_ = false;                  // the law has run in this excursion since it began
  bool overrode_ = false;                     // the last period ran full on or full off
  bool forced_ = false;                       // the last period's law applied whatever the action
  double vo_prev_v_ = 0.0, il_prev_a_ = 0.0;  // the last sample, for the load-current estimate
  std::optional<control::DoubleLoopPi> pi_;   // cascade signal only
  std::optional<control::DoubleLoopPi> pi_before_;     // its state before this step's law update
  std::optional<control::TimeOptimalController> toc_;  // toc_action only
  bool delegated_ = false;                             // toc has the converter
  bool take_back_ = false;                             // toc_take_back
  bool ramped_handover_ = false;                       // toc_startup_ramp
  bool handed_over_ = false;  // toc handed over last period: the law continues from its PI
  double run_toc(const control::Measurement& m);
  double finish_law(double duty, const control::Measurement& m, bool delegate);
};

/// eq. (12) with a floor: r = beta / max(|e|, e_floor) if |e| < eps, else -alpha |e|.
/// Termination when vo leaves [v_low, v_high] once vo has exceeded v_low (start-up from rest
/// starts below it), with reward -termination_penalty.
struct RewardConfig {
  double alpha = 1e-2;
  double beta = 1e-3;
  double eps_v = 0.5;
  double e_floor_v = 0.01;
  double v_low_v = 50.0;
  double v_high_v = 150.0;
  double termination_penalty = 10.0;
  /// Not in the paper: minus this times |d_t - d_{t-1}| per step, against dithering (0 = off).
  double duty_change_penalty = 0.0;
};
Status validate(const RewardConfig& c);

/// The largest |reward| of one agent step under `c` with reference `vref_v`: the bonus
/// beta / e_floor, the error cost alpha |e| up to the termination bounds, or the termination
/// penalty, plus the largest duty-change cost (|d_t - d_t-1| <= 1).
double reward_bound(const RewardConfig& c, double vref_v);

inline double reward(const RewardConfig& c, double e_v) {
  const double a = std::abs(e_v);
  if (a < c.eps_v) return c.beta / std::max(a, c.e_floor_v);
  return -c.alpha * a;
}

}  // namespace buckrl::rl
