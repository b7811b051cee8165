#pragma once
/// Experience collection, the part of training both the local trainer and an actor run: act
/// epsilon-greedily on a critic's Q values in every lane of a vector environment, step it, and
/// turn the steps into n-step transitions. Knows nothing of replay or transport: each step's
/// completed transitions come back in preallocated blocks for the caller to insert or send.
///
/// Contract: not thread-safe; `step` allocates nothing after the first call; deterministic
/// given the environment's seed and `action_seed`.

#include <cstdint>
#include <deque>
#include <random>
#include <vector>

#include "rl/converter_env.hpp"
#include "rl/critic.hpp"
#include "rl/nstep.hpp"
#include "rl/replay.hpp"

namespace buckrl::rl {

/// The n-step transitions one collector step completed. Column k of `obs` / `next_obs` and
/// entry k of the vectors is transition k, for k < size; valid until the next step.
struct CollectedStep {
  int size = 0;
  Matrix obs, next_obs;  ///< obs_dim x capacity
  std::vector<std::int32_t> action, lane;
  std::vector<float> reward, discount;
  std::vector<std::uint8_t> terminated, truncated;
  /// Transition k as the replay takes it.
  TransitionView view(int k) const;
};

class ExperienceCollector {
 public:
  /// Collects from `env`, which must outlive the collector; resets all its lanes.
  /// `n_step` >= 1 and `gamma` in [0, 1] (std::invalid_argument otherwise).
  ExperienceCollector(ConverterEnv& env, int n_step, double gamma, std::uint64_t action_seed);

  /// One step of every lane: a uniformly random action with probability `epsilon`, else the
  /// argmax of `online`'s Q(s, .) (one batched forward pass). Returns the transitions this step
  /// completed; episode ends are in ended().
  const CollectedStep& step(Critic& online, double epsilon);
  /// The episodes the last step ended (lane, return, length, terminated).
  const std::vector<EpisodeEnd>& ended() const { return ended_; }
  /// Environment steps so far (lanes x steps).
  std::uint64_t env_steps() const { return env_steps_; }
  std::uint64_t episodes() const { return episodes_; }
  /// Mean return of the last 100 episodes; 0 before the first.
  double mean_return() const;
  ConverterEnv& env() { return env_; }
  const std::vector<std::int32_t>& last_actions() const { return act_; }

  /// Initial priorities |Q(s, a) - (r + discount max_a' Q_target(s', a'))| of the last step's
  /// transitions into `out` (size() entries; a non-finite error becomes 0): two batched
  /// forward passes, no per-transition resize.
  void initial_priorities(Critic& online, Critic& target, std::vector<float>& out);

 private:
  ConverterEnv& env_;
  std::vector<NStepAccumulator> nstep_;
  std::mt19937_64 rng_;
  std::uniform_real_distribution<double> unit_{0.0, 1.0};
  std::uniform_int_distribution<int> any_action_;
  Matrix prev_obs_, q_, q_next_;
  std::vector<std::int32_t> act_;
  std::vector<EpisodeEnd> ended_;
  CollectedStep out_;
  std::deque<double> recent_returns_;
  std::uint64_t env_steps_ = 0, episodes_ = 0;
};

}  // namespace buckrl::rl
