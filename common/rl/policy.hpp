#pragma once
/// A trained DQN as a voltage controller: the same `control::Controller` interface as the PI,
/// so `buckrl eval` scores both identically. Greedy: exploration belongs to training
/// (rl::ExperienceCollector).

#include <cstdint>
#include <memory>
#include <string>

#include "control/controller.hpp"
#include "rl/critic.hpp"
#include "rl/mdp.hpp"

namespace buckrl::rl {

/// Contract: acts every `periods_per_step` calls of `update` (the agent sample time) and holds
/// its duty in between; `update` does not allocate after the first call. Not thread-safe.
class DqnPolicy final : public control::Controller {
 public:
  DqnPolicy(const ObservationConfig& obs, const ActionConfig& actions, int periods_per_step,
            double period_s, std::unique_ptr<Critic> critic, std::string name = "dqn");
  void reset() override;
  double update(const control::Measurement& m) override;
  std::string name() const override { return name_; }
  const ActionSpace& actions() const { return actions_; }
  Critic& critic() { return *critic_; }
  /// Ablation: always take action `a` (its carrier law alone, no decisions); -1 = greedy.
  /// Throws std::out_of_range for an action outside [0, size).
  void hold_action(int a);
  /// The action of the last agent step (-1 before the first) and the observation it was chosen
  /// on (obs_dim x 1): what an exported controller is checked against, step by step.
  int last_action() const { return action_; }
  const Matrix& last_observation() const { return obs_; }
  /// Agent steps taken since reset (one per periods_per_step calls of update).
  std::uint64_t agent_steps() const { return steps_; }
  /// Whether the last agent step's action decided its duty (Modulator::law_forced false): where
  /// it did not, every action gave the law's duty.
  bool last_action_decided() const { return !modulator_.law_forced(); }

 private:
  ObservationBuilder builder_;
  ActionSpace actions_;
  Modulator modulator_;
  int periods_per_step_;
  double agent_dt_s_;
  std::unique_ptr<Critic> critic_;
  std::string name_;
  Matrix obs_, q_;
  int calls_ = 0;
  double duty_ = 0.0;
  int held_ = -1;
  int action_ = -1;
  std::uint64_t steps_ = 0;
};

}  // namespace buckrl::rl
