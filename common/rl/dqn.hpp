#pragma once
/// DQN learning step on a replay batch: Double DQN or max targets from a target network,
/// Huber or MSE loss weighted by importance weights, Adam with global gradient-norm clipping,
/// hard or Polyak target updates. Reused unchanged by the local trainer and the distributed
/// learner. Contract: `update` is O(batch x actions x width), allocation-free after the first
/// call at a batch size, deterministic, not thread-safe.

#include <array>
#include <cstdint>
#include <memory>
#include <string>

#include "rl/critic.hpp"
#include "rl/replay.hpp"
#include "util/enum_names.hpp"
#include "util/status.hpp"

namespace buckrl::rl {

struct DqnConfig {
  double lr = 1e-3;    ///< Adam learning rate (Table II).
  double gamma = 0.9;  ///< Discount (Table II).
  int n_step = 1;
  bool double_dqn = true;
  enum class Loss { kHuber, kMse } loss = Loss::kHuber;
  double huber_delta = 1.0;
  double grad_clip_norm = 10.0;  ///< 0 = off.
  int target_update_every = 0;   ///< Hard copy every K updates; 0 = Polyak with `tau`.
  double tau = 1e-3;             ///< Polyak smoothing (the authors' 1e-3).
  double adam_beta1 = 0.9, adam_beta2 = 0.999, adam_eps = 1e-8;
};
inline constexpr std::array<util::EnumName<DqnConfig::Loss>, 2> kLossNames{
    {{DqnConfig::Loss::kHuber, "huber"}, {DqnConfig::Loss::kMse, "mse"}}};
Status validate(const DqnConfig& c);

struct UpdateStats {
  double loss = 0.0;
  double mean_q = 0.0;
  double grad_norm = 0.0;
};

class Dqn {
 public:
  Dqn(const DqnConfig& config, std::unique_ptr<Critic> online);

  const DqnConfig& config() const { return config_; }
  Critic& online() { return *online_; }
  Critic& target() { return *target_; }
  const Critic& online() const { return *online_; }
  const Critic& target() const { return *target_; }
  std::uint64_t updates() const { return updates_; }
  /// Version of the target network: bumps when it changes (every update with Polyak).
  std::uint64_t target_version() const { return target_version_; }

  /// One gradient step on `batch`; writes |TD error| per item into `td_abs` (for priorities).
  UpdateStats update(const Batch& batch, Vector& td_abs);
  /// Greedy action for one observation (obs_dim floats).
  std::int32_t greedy(const float* obs);
  /// Greedy actions for a batch (obs_dim x B).
  void greedy(const Eigen::Ref<const Matrix>& obs, std::vector<std::int32_t>& out);

  /// The loss gradient of the last update, after clipping (for tests and diagnostics).
  const Vector& last_gradient() const { return grad_; }
  /// Adam state and counters, for checkpoints.
  Vector& adam_m() { return m_; }
  Vector& adam_v() { return v_; }
  void set_counters(std::uint64_t updates, std::uint64_t target_version) {
    updates_ = updates;
    target_version_ = target_version;
  }

 private:
  DqnConfig config_;
  std::unique_ptr<Critic> online_, target_;
  Vector grad_, m_, v_, q_, y_, dq_;
  Matrix q_next_target_, q_next_online_, q_one_;
  IndexVector actions_;
  std::uint64_t updates_ = 0, target_version_ = 0;
};

}  // namespace buckrl::rl
