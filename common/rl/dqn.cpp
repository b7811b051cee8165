#include "rl/dqn.hpp"

#include <fmt/format.h>

#include <cmath>
#include <stdexcept>

namespace buckrl::rl {

Status validate(const DqnConfig& c) {
  if (!(c.lr > 0.0) || !std::isfinite(c.lr))
    return Status::error(fmt::format("lr must be > 0 (got {})", c.lr));
  if (!(c.gamma >= 0.0 && c.gamma < 1.0))
    return Status::error(fmt::format("gamma must be in [0, 1) (got {})", c.gamma));
  if (c.n_step < 1 || c.n_step > 64) return Status::error("n_step must be in [1, 64]");
  if (!(c.huber_delta > 0.0)) return Status::error("huber_delta must be > 0");
  if (!(c.grad_clip_norm >= 0.0)) return Status::error("grad_clip_norm must be >= 0");
  if (c.target_update_every < 0) return Status::error("target_update_every must be >= 0");
  if (c.target_update_every == 0 && !(c.tau > 0.0 && c.tau <= 1.0))
    return Status::error("tau must be in (0, 1]");
  return {};
}

Dqn::Dqn(const DqnConfig& config, std::unique_ptr<Critic> online)
    : config_(config), online_(std::move(online)), target_(online_->clone()) {
  if (Status e = validate(config); !e.ok()) throw std::invalid_argument("dqn: " + e.message());
  m_.setZero(online_->params().size());
  v_.setZero(online_->params().size());
}

UpdateStats Dqn::update(const Batch& batch, Vector& td_abs) {
  const Eigen::Index n = static_cast<Eigen::Index>(batch.size);
  const int dim = batch.obs_dim;
  const Eigen::Map<const Matrix> obs(batch.obs.data(), dim, n);
  const Eigen::Map<const Matrix> next(batch.next_obs.data(), dim, n);
  actions_ = Eigen::Map<const IndexVector>(batch.action.data(), n);

  // Targets y = r + discount * Q_target(s', a*), a* from the online net (Double DQN) or the max.
  target_->q_all(next, q_next_target_);
  if (config_.double_dqn) online_->q_all(next, q_next_online_);
  y_.resize(n);
  for (Eigen::Index b = 0; b < n; ++b) {
    float boot;
    if (config_.double_dqn) {
      Eigen::Index a;
      q_next_online_.col(b).maxCoeff(&a);
      boot = q_next_target_(a, b);
    } else {
      boot = q_next_target_.col(b).maxCoeff();
    }
    y_[b] = batch.reward[b] + batch.discount[b] * boot;
  }

  online_->q_taken(obs, actions_, q_);
  dq_.resize(n);
  td_abs.resize(n);
  double loss = 0.0;
  const double delta = config_.huber_delta;
  for (Eigen::Index b = 0; b < n; ++b) {
    const double d = q_[b] - y_[b];
    const double w = batch.weight[b];
    td_abs[b] = static_cast<float>(std::abs(d));
    double l, g;
    if (config_.loss == DqnConfig::Loss::kMse) {
      l = 0.5 * d * d;
      g = d;
    } else if (std::abs(d) <= delta) {
      l = 0.5 * d * d;
      g = d;
    } else {
      l = delta * (std::abs(d) - 0.5 * delta);
      g = delta * (d > 0 ? 1.0 : -1.0);
    }
    loss += w * l;
    dq_[b] = static_cast<float>(w * g / static_cast<double>(n));
  }
  online_->backward(dq_, grad_);

  UpdateStats s;
  s.loss = loss / static_cast<double>(n);
  s.mean_q = q_.mean();
  s.grad_norm = grad_.norm();
  if (config_.grad_clip_norm > 0.0 && s.grad_norm > config_.grad_clip_norm)
    grad_ *= static_cast<float>(config_.grad_clip_norm / s.grad_norm);

  // Adam.
  ++updates_;
  const float b1 = static_cast<float>(config_.adam_beta1),
              b2 = static_cast<float>(config_.adam_beta2);
  m_ = b1 * m_ + (1.0f - b1) * grad_;
  v_ = b2 * v_ + (1.0f - b2) * grad_.cwiseProduct(grad_);
  const double c1 = 1.0 - std::pow(config_.adam_beta1, static_cast<double>(updates_));
  const double c2 = 1.0 - std::pow(config_.adam_beta2, static_cast<double>(updates_));
  const float step = static_cast<float>(config_.lr * std::sqrt(c2) / c1);
  online_->params().array() -=
      step * m_.array() /
      (v_.array().sqrt() + static_cast<float>(config_.adam_eps * std::sqrt(c2)));

  if (config_.target_update_every > 0) {
    if (updates_ % static_cast<std::uint64_t>(config_.target_update_every) == 0) {
      target_->params() = online_->params();
      ++target_version_;
    }
  } else {
    const float tau = static_cast<float>(config_.tau);
    target_->params() = (1.0f - tau) * target_->params() + tau * online_->params();
    ++target_version_;
  }
  return s;
}

std::int32_t Dqn::greedy(const float* obs) {
  const Eigen::Map<const Matrix> o(obs, online_->arch().obs_dim, 1);
  online_->q_all(o, q_one_);
  Eigen::Index a;
  q_one_.col(0).maxCoeff(&a);
  return static_cast<std::int32_t>(a);
}

void Dqn::greedy(const Eigen::Ref<const Matrix>& obs, std::vector<std::int32_t>& out) {
  online_->q_all(obs, q_one_);
  out.resize(obs.cols());
  for (Eigen::Index b = 0; b < obs.cols(); ++b) {
    Eigen::Index a;
    q_one_.col(b).maxCoeff(&a);
    out[b] = static_cast<std::int32_t>(a);
  }
}

}  // namespace buckrl::rl
