#pragma once
/// buckrl-actor: K converter environments on the batched simulator, acting epsilon-greedily
/// with the newest weights from the learner, streaming n-step transitions with initial
/// priorities from its own network copy, and publishing its statistics.

#include <cstdint>
#include <optional>
#include <string>

#include "process/process.hpp"

namespace buckrl::actor {

struct ActorOptions {
  process::ServiceOptions service;
  int actor_index = 0;  ///< i in [0, num_actors): its epsilon and seeds depend on it.
  int num_actors = 1;
  /// Ask the learner for an index and actor count (--actor-index auto): docker-compose
  /// scales identical containers.
  bool ask_index = false;
  std::optional<double> epsilon;  ///< Fixed epsilon; else Ape-X base^(1 + 7 i / (N - 1)).
  double epsilon_base = 0.4;
  std::optional<int> num_envs;      ///< Override of env.num_envs.
  int batch_transitions = 256;      ///< Transitions per published batch.
  std::uint64_t max_env_steps = 0;  ///< Stop after this many steps (0 = until stopped).
  double stats_period_s = 0.5;
  /// Exit (code 3) after this long without a learner: none matched yet, or none heard from
  /// since the last one (its stats come twice a second). 0 = wait for ever.
  double learner_timeout_s = 60.0;
  /// CPU priority the actor takes (set_priority): on a host it shares with the learner the
  /// learner is the bottleneck, and 64 actors at its priority left it half a core
  /// (buckrl-bench-scale).
  std::string priority = "idle";
  bool quiet = false;
};

/// Applies `priority` to the calling thread (and the threads it starts later): "idle"
/// (SCHED_IDLE: runs only on CPU nothing else wants), "low" (nice 10) or "normal" (unchanged).
/// Empty on success, else why not.
std::string set_priority(const std::string& priority);

/// Ape-X per-actor exploration: base^(1 + 7 i / (N - 1)), base^1 for a single actor.
double apex_epsilon(double base, int index, int count);

/// Runs until stopped (SIGINT/SIGTERM) or max_env_steps; returns the exit code.
int run_actor(const ActorOptions& options);

}  // namespace buckrl::actor
