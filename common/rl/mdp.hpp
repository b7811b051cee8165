#pragma once
/// The paper's MDP for the buck converter: observation (eq. 11), carrier-tuning or duty-level
/// actions, reward (eq. 12) and termination.

#include <Eigen/Core>
#include <array>
#include <string>
#include <vector>

#include "control/controller.hpp"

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
bool parse_feature(const std::string& name, Feature& out);
std::string to_string(Feature f);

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
std::string validate(const ObservationConfig& c);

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
struct ActionConfig {
  enum class Mode { kCarrier, kDuty } mode = Mode::kCarrier;
  std::vector<double> duties;  ///< Duty mode.
  std::vector<double> xi;      ///< Carrier levels (carrier mode).
  std::vector<double> zeta;    ///< Carrier amplitudes > 0 (carrier mode).
  double modulation = 0.5;     ///< Modulating level m.
  /// The default grid: see action_space.cpp.
  static ActionConfig paper_carrier();
  static ActionConfig authors_duties();  ///< 0.44:0.01:0.55
};
std::string validate(const ActionConfig& c);

class ActionSpace {
 public:
  explicit ActionSpace(const ActionConfig& c);
  int size() const { return static_cast<int>(duty_.size()); }
  double duty(int a) const { return duty_[a]; }
  /// num_actions x feature_dim: (xi, zeta) per action in carrier mode, the duty in duty mode.
  const Eigen::MatrixXf& features() const { return features_; }
  int feature_dim() const { return static_cast<int>(features_.cols()); }
  /// The action whose duty is closest to `d`.
  int nearest(double d) const;

 private:
  std::vector<double> duty_;
  Eigen::MatrixXf features_;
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
std::string validate(const RewardConfig& c);

inline double reward(const RewardConfig& c, double e_v) {
  const double a = std::abs(e_v);
  if (a < c.eps_v) return c.beta / std::max(a, c.e_floor_v);
  return -c.alpha * a;
}

}  // namespace buckrl::rl
