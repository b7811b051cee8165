#include "rl/mdp.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <stdexcept>

namespace buckrl::rl {

Status validate(const ObservationConfig& c) {
  if (c.features.empty()) return Status::error("features: at least one feature");
  for (auto [n, v] : {std::pair{"vo_scale_v", c.vo_scale_v},
                      {"e_scale_v", c.e_scale_v},
                      {"e_clip", c.e_clip},
                      {"dvdt_scale_v_per_s", c.dvdt_scale_v_per_s},
                      {"il_scale_a", c.il_scale_a},
                      {"e_int_scale_v_s", c.e_int_scale_v_s}})
    if (!(v > 0.0) || !std::isfinite(v))
      return Status::error(fmt::format("{} must be > 0 (got {})", n, v));
  return {};
}

void ObservationBuilder::reset(const control::Measurement& first) {
  vo_prev_ = first.vo_v;
  e_int_ = 0.0;
  first_ = true;
}

void ObservationBuilder::observe(const control::Measurement& m, double dt_s, double prev_duty,
                                 float* out) {
  const double e = m.vo_v - c_.vref_v;
  const double e_prev = vo_prev_ - c_.vref_v;
  const double dvdt = first_ ? 0.0 : (m.vo_v - vo_prev_) / dt_s;
  e_int_ = std::clamp(e_int_ + e * dt_s, -c_.e_clip * c_.e_int_scale_v_s,
                      c_.e_clip * c_.e_int_scale_v_s);
  auto clip = [&](double x) { return std::clamp(x, -c_.e_clip, c_.e_clip); };
  for (std::size_t i = 0; i < c_.features.size(); ++i) {
    double v = 0.0;
    switch (c_.features[i]) {
      case Feature::kVo:
        v = m.vo_v / c_.vo_scale_v;
        break;
      case Feature::kVoDelay:
        v = vo_prev_ / c_.vo_scale_v;
        break;
      case Feature::kDvoDt:
      case Feature::kDeDt:
        v = clip(dvdt / c_.dvdt_scale_v_per_s);
        break;
      case Feature::kE:
        v = clip(e / c_.e_scale_v);
        break;
      case Feature::kEDelay:
        v = clip(e_prev / c_.e_scale_v);
        break;
      case Feature::kIl:
        v = m.il_a / c_.il_scale_a;
        break;
      case Feature::kEIntegral:
        v = e_int_ / c_.e_int_scale_v_s;
        break;
      case Feature::kPrevDuty:
        v = prev_duty;
        break;
    }
    out[i] = static_cast<float>(v);
  }
  vo_prev_ = m.vo_v;
  first_ = false;
}

ActionConfig ActionConfig::paper_carrier() {
  // Levels around the operating point m - xi ~ 0 give fine duty steps at the large amplitude,
  // the extreme levels reach saturation (d = 0 and d = 1) at the unit amplitude.
  ActionConfig c;
  c.mode = Mode::kCarrier;
  // zeta = 1: duties 1, 0.8, 0.6, 0.55, 0.5, 0.45, 0.4, 0.2, 0; zeta = 5: 0.8, 0.56, 0.52,
  // 0.51, 0.5, 0.49, 0.48, 0.44, 0.2 (steady duty Vref/Vin is 0.45-0.56 for Vin 180-220 V).
  c.xi = {-1.0, 0.2, 0.4, 0.45, 0.5, 0.55, 0.6, 0.8, 2.0};
  c.zeta = {1.0, 5.0};
  c.modulation = 0.5;
  return c;
}

ActionConfig ActionConfig::authors_duties() {
  ActionConfig c;
  c.mode = Mode::kDuty;
  for (int i = 44; i <= 55; ++i) c.duties.push_back(i / 100.0);
  return c;
}

namespace {

// The model the toc action's controller believes (c.toc), with the law `pi` to hand over to
// and that law's Vref and sample period.
control::TocConfig toc_model(const ActionConfig& c, const control::PiConfig& pi) {
  control::TocConfig t = c.toc;
  t.vref_v = pi.vref_v;
  t.sample_period_s = pi.sample_period_s;
  t.pi = pi;
  return t;
}

}  // namespace

Status validate(const ActionConfig& c) {
  if (c.mode == ActionConfig::Mode::kDuty) {
    if (c.duties.size() < 2) return Status::error("duties: at least two duty levels");
    for (double d : c.duties)
      if (!(d >= 0.0 && d <= 1.0))
        return Status::error(fmt::format("duties: {} is outside [0, 1]", d));
    return {};
  }
  if (c.xi.empty() || c.zeta.empty()) return Status::error("carrier mode needs xi and zeta lists");
  if (c.xi.size() * c.zeta.size() < 2)
    return Status::error("carrier grid needs at least two actions");
  for (double z : c.zeta)
    if (!(z > 0.0) || !std::isfinite(z))
      return Status::error(fmt::format("zeta: {} must be > 0", z));
  for (double x : c.xi)
    if (!std::isfinite(x)) return Status::error("xi: values must be finite");
  if (!std::isfinite(c.modulation)) return Status::error("modulation must be finite");
  if (!(c.current_limit_a >= 0.0 && std::isfinite(c.current_limit_a)))
    return Status::error("current_limit_a must be >= 0 (0 = none)");
  if (c.signal == ActionConfig::Signal::kCascade) {
    if (Status e = control::validate(c.cascade); !e.ok()) return e.prefixed("cascade_");
    if (!(c.law_band_v >= 0.0 && std::isfinite(c.law_band_v)))
      return Status::error("law_band_v must be >= 0 (0 = off)");
    if (!(c.law_settle_s >= 0.0 && std::isfinite(c.law_settle_s)))
      return Status::error("law_settle_s must be >= 0 (0 = the start-up ends on reaching Vref)");
    if (!(c.cascade_capacitance_f >= 0.0 && std::isfinite(c.cascade_capacitance_f)))
      return Status::error("cascade_capacitance_f must be >= 0 (0 = resume at the sampled iL)");
    if (c.override_once_per_excursion && c.law_band_v <= 0.0)
      return Status::error(
          "override_once_per_excursion needs law_band_v > 0 (an excursion ends in that band)");
    if (c.law_settle_s > 0.0 && c.law_band_v <= 0.0)
      return Status::error(
          "law_settle_s needs law_band_v > 0 (it counts the time inside that band)");
    if (c.toc_action)
      if (Status e = control::validate(toc_model(c, c.cascade)); !e.ok()) return e.prefixed("toc_");
  }
  if (c.toc_take_back && !c.toc_action) return Status::error("toc_take_back needs toc_action");
  if (c.signal != ActionConfig::Signal::kCascade && c.toc_action) {
    return Status::error("toc_action needs signal = \"cascade\" (toc hands over to that law)");
  }
  if (c.signal == ActionConfig::Signal::kFeedback) {
    if (!(c.kp_per_v >= 0.0 && std::isfinite(c.kp_per_v)))
      return Status::error("kp_per_v must be >= 0");
    if (!(c.kd_s_per_v >= 0.0 && std::isfinite(c.kd_s_per_v)))
      return Status::error("kd_s_per_v must be >= 0");
    if (!(c.ki_per_v_s >= 0.0 && std::isfinite(c.ki_per_v_s)))
      return Status::error("ki_per_v_s must be >= 0");
    if (!(c.integral_band_v > 0.0)) return Status::error("integral_band_v must be > 0");
    if (!(c.integral_limit >= 0.0 && std::isfinite(c.integral_limit)))
      return Status::error("integral_limit must be >= 0");
  }
  return {};
}

ActionSpace::ActionSpace(const ActionConfig& c) : config_(c) {
  if (Status e = validate(c); !e.ok()) throw std::invalid_argument("actions: " + e.message());
  if (c.mode == ActionConfig::Mode::kDuty) {
    duty_ = c.duties;
    features_.resize(size(), 1);
    for (int a = 0; a < size(); ++a) features_(a, 0) = static_cast<float>(duty_[a]);
    return;
  }
  carrier_ = true;
  features_.resize(static_cast<Eigen::Index>(c.xi.size() * c.zeta.size()), 2);
  int a = 0;
  for (double z : c.zeta)
    for (double x : c.xi) {
      xi_.push_back(x);
      zeta_.push_back(z);
      duty_.push_back(duty(a, c.modulation));
      features_(a, 0) = static_cast<float>(x);
      features_(a, 1) = static_cast<float>(z);
      if (c.signal == ActionConfig::Signal::kCascade && x == 0.5 && z == 1.0 && law_index_ < 0)
        law_index_ = a;
      ++a;
    }
  if (!c.toc_action) return;
  // Until toc takes the excursion the action gives the law's duty, as the law action does;
  // its features (modulation, 0) are no carrier's (zeta > 0).
  toc_index_ = a;
  xi_.push_back(c.modulation);
  zeta_.push_back(1.0);
  duty_.push_back(duty(a, c.modulation));
  features_.conservativeResize(a + 1, 2);
  features_(a, 0) = static_cast<float>(c.modulation);
  features_(a, 1) = 0.0f;
}

double ActionSpace::duty(int a, double m) const {
  if (!carrier_) return duty_[a];
  // Carrier from xi - zeta/2 to xi + zeta/2, on while m is above it.
  return std::clamp(0.5 + (m - xi_[a]) / zeta_[a], 0.0, 1.0);
}

Modulator::Modulator(const ActionConfig& c, double vref_v, double agent_dt_s)
    : modulation_(c.modulation),
      kp_(c.kp_per_v),
      kd_(c.kd_s_per_v),
      ki_(c.ki_per_v_s),
      band_v_(c.integral_band_v),
      limit_(c.integral_limit),
      vref_v_(vref_v),
      current_limit_a_(c.current_limit_a),
      law_band_v_(c.law_band_v),
      feedback_(c.mode == ActionConfig::Mode::kCarrier &&
                c.signal == ActionConfig::Signal::kFeedback),
      law_at_startup_(c.law_at_startup),
      law_settle_s_(c.law_settle_s),
      agent_dt_s_(agent_dt_s),
      capacitance_f_(c.cascade_capacitance_f),
      toward_vref_(c.override_toward_vref),
      once_(c.override_once_per_excursion) {
  if (c.mode == ActionConfig::Mode::kCarrier && c.signal == ActionConfig::Signal::kCascade) {
    control::PiConfig p = c.cascade;
    p.vref_v = vref_v;
    p.sample_period_s = agent_dt_s;
    pi_.emplace(p, "cascade");
    if (c.toc_action) {
      toc_.emplace(toc_model(c, p), "toc");
      take_back_ = c.toc_take_back;
      ramped_handover_ = c.toc.startup_ramp;
    }
  }
}

void Modulator::reset(double vo_v) {
  e_prev_v_ = vo_v - vref_v_;
  integral_v_s_ = 0.0;
  if (pi_) pi_->reset();
  if (toc_) toc_->reset();
  reached_ = overrode_ = excursion_ = handed_back_ = delegated_ = handed_over_ = false;
  holding_ = law_at_startup_;
  settled_s_ = 0.0;
}

double Modulator::level(const control::Measurement& m, double dt_s) {
  if (pi_) {
    if (handed_over_)
      *pi_ = toc_->pi();  // preset by toc at its hand-over: the law moves on from toc's duty
    else if (overrode_ && capacitance_f_ > 0.0)
      pi_->resume_at(0.5 * (il_prev_a_ + m.il_a) - capacitance_f_ * (m.vo_v - vo_prev_v_) / dt_s);
    vo_prev_v_ = m.vo_v;
    il_prev_a_ = m.il_a;
    pi_before_ = *pi_;
    return level_ = pi_->update(m);
  }
  if (!feedback_) return level_ = modulation_;
  const double vo_v = m.vo_v;
  const double e = vo_v - vref_v_;
  const double de_dt = (e - e_prev_v_) / dt_s;
  e_prev_v_ = e;
  if (std::abs(e) < band_v_) integral_v_s_ += e * dt_s;
  if (ki_ > 0.0) integral_v_s_ = std::clamp(integral_v_s_, -limit_ / ki_, limit_ / ki_);
  return level_ = modulation_ - (kp_ * e + kd_ * de_dt + ki_ * integral_v_s_);
}

double Modulator::finish(double duty, const control::Measurement& m, bool delegate) {
  if (!pi_) return limit_current(duty, m.il_a);
  handed_over_ = false;
  if (delegated_ && (delegate || !take_back_)) {
    forced_ = !take_back_;  // without take-back toc keeps the excursion whatever the action
    return run_toc(m);
  }
  delegated_ = false;  // another action took the excursion back from toc
  const double d = finish_law(duty, m, delegate);
  // toc follows the load while the law or an override acts (not in a period it ran itself).
  if (toc_ && !delegated_ && !handed_over_) toc_->observe(m, d);
  return d;
}

double Modulator::run_toc(const control::Measurement& m) {
  const double d = toc_->update(m);
  overrode_ = excursion_ = true;
  delegated_ = !toc_->pi_active();
  handed_over_ = !delegated_;
  // A ramped start-up hand-over (TocConfig::startup_ramp) approaches Vref from below: its
  // samples may never reach it, and the hold after the excursion would never end.
  if (handed_over_ && ramped_handover_) reached_ = true;
  return d;
}

double Modulator::finish_law(double duty, const control::Measurement& m, bool delegate) {
  const bool in_band = std::abs(m.vo_v - vref_v_) < law_band_v_;
  // An excursion the policy acted on ends when vo is back in the band; the law then holds
  // until it has settled there, as after the start-up, so the policy cannot kick the law at
  // the band's edge period after period (a limit cycle).
  if (in_band && excursion_) {
    excursion_ = false;
    handed_back_ = false;
    holding_ = law_settle_s_ > 0.0;
    settled_s_ = 0.0;
  }
  if (holding_) {
    reached_ = reached_ || m.vo_v >= vref_v_;
    settled_s_ = reached_ && in_band ? settled_s_ + agent_dt_s_ : 0.0;
    // Half a period of slack: law_settle_s = k periods ends after k periods in band.
    holding_ = !(reached_ && settled_s_ >= law_settle_s_ - 0.5 * agent_dt_s_);
  }
  const bool up = duty > level_;
  // Full on above Vref and full off below it only push vo further away; the law's own current
  // loop already brings the current down (or up) from where an override left it.
  const bool away = toward_vref_ && (up ? m.vo_v > vref_v_ : m.vo_v < vref_v_);
  forced_ = in_band || holding_ || (once_ && handed_back_);
  if (delegate && toc_ && !forced_) {
    toc_->engage();
    return run_toc(m);
  }
  overrode_ = !(forced_ || is_law(duty) || away);
  handed_back_ = handed_back_ || (excursion_ && !overrode_);
  excursion_ = excursion_ || overrode_;
  if (!overrode_) return level_;
  *pi_ = *pi_before_;  // this period runs the pinned current loop instead of the law
  return pi_->update_pinned(
      m, up ? std::numeric_limits<double>::infinity() : -std::numeric_limits<double>::infinity());
}

int ActionSpace::nearest(double d) const {
  int best = 0;
  for (int a = 1; a < size(); ++a)
    if (std::abs(duty_[a] - d) < std::abs(duty_[best] - d)) best = a;
  return best;
}

double reward_bound(const RewardConfig& c, double vref_v) {
  const double e_max = std::max(std::fabs(vref_v - c.v_low_v), std::fabs(c.v_high_v - vref_v));
  return std::max({c.beta / c.e_floor_v, c.alpha * e_max, c.termination_penalty}) +
         c.duty_change_penalty;
}

Status validate(const RewardConfig& c) {
  if (!(c.alpha >= 0.0) || !(c.beta >= 0.0)) return Status::error("alpha and beta must be >= 0");
  if (!(c.eps_v > 0.0)) return Status::error("eps_v must be > 0");
  if (!(c.e_floor_v > 0.0))
    return Status::error("e_floor_v must be > 0 (beta/|e| is unbounded at e = 0)");
  if (!(c.v_low_v < c.v_high_v)) return Status::error("v_low_v must be below v_high_v");
  if (!(c.termination_penalty >= 0.0)) return Status::error("termination_penalty must be >= 0");
  if (!(c.duty_change_penalty >= 0.0)) return Status::error("duty_change_penalty must be >= 0");
  return {};
}

}  // namespace buckrl::rl
