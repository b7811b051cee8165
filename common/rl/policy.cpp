#include "rl/policy.hpp"

#include <stdexcept>

namespace buckrl::rl {

DqnPolicy::DqnPolicy(const ObservationConfig& obs, const ActionConfig& actions,
                     int periods_per_step, double period_s, std::unique_ptr<Critic> critic,
                     std::string name)
    : builder_(obs),
      actions_(actions),
      modulator_(actions, obs.vref_v, periods_per_step * period_s),
      periods_per_step_(periods_per_step),
      agent_dt_s_(periods_per_step * period_s),
      critic_(std::move(critic)),
      name_(std::move(name)) {
  if (periods_per_step < 1) throw std::invalid_argument("policy: periods_per_step must be >= 1");
  if (critic_->arch().obs_dim != builder_.dim() || critic_->arch().num_actions != actions_.size())
    throw std::invalid_argument("policy: critic does not match the observation and action sizes");
  obs_.resize(builder_.dim(), 1);
}

void DqnPolicy::reset() {
  calls_ = 0;
  duty_ = 0.0;
  action_ = -1;
  steps_ = 0;
}

void DqnPolicy::hold_action(int a) {
  if (a < -1 || a >= actions_.size())
    throw std::out_of_range("policy: action " + std::to_string(a) + " is not in [0, " +
                            std::to_string(actions_.size()) + ")");
  held_ = a;
}

double DqnPolicy::update(const control::Measurement& m) {
  if (calls_ == 0) {
    builder_.reset(m);
    modulator_.reset(m.vo_v);
  }
  if (calls_ % periods_per_step_ == 0) {
    builder_.observe(m, agent_dt_s_, duty_, obs_.data());
    int a;
    if (held_ >= 0) {
      a = held_;
    } else {
      critic_->q_all(obs_, q_);
      Eigen::Index best;
      q_.col(0).maxCoeff(&best);
      a = static_cast<int>(best);
    }
    duty_ = modulator_.finish(actions_.duty(a, modulator_.level(m, agent_dt_s_)), m,
                              actions_.delegates(a));
    action_ = a;
    ++steps_;
  }
  ++calls_;
  return duty_;
}

}  // namespace buckrl::rl
