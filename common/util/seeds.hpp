#pragma once
/// Every random stream of a run derives from its one seed (`run.seed`) here, and nowhere else.
///
/// The rule (EnvPool's convention, base seed + env id, for everything that is an environment):
/// - critic initial weights: the run seed, in every process, so an actor's version 0 is the
///   learner's;
/// - the replay's sampler: run seed + 7777;
/// - environments of a process: a process base, and lane i of it seeds base + i (plant draws)
///   and (base + i) ^ 0x9e37... (episode events, a second stream apart from the plant draws);
///   the local trainer's base is the run seed (plus the env steps already taken, on a resume,
///   so a resumed run does not replay its first episodes); actor k's is
///   run seed + 1 000 003 (k + 1), far enough apart that no two processes share a lane seed;
/// - the exploration stream of a process (epsilon draws and random actions): its base xor a
///   constant, the local trainer's and the actors' kept apart.
///
/// The constants are those of the first releases: changing one changes every seeded result the
/// README quotes, so they stay as they are.

#include <cstdint>

namespace buckrl::util {

/// Seed of the critic's initial weights.
constexpr std::uint64_t critic_seed(std::uint64_t run_seed) { return run_seed; }

/// Seed of the prioritized replay's sampler.
constexpr std::uint64_t replay_seed(std::uint64_t run_seed) { return run_seed + 7777; }

/// Seed of environment `env_id` of a stream with base `base` (plant draws).
constexpr std::uint64_t env_seed(std::uint64_t base, std::uint64_t env_id) { return base + env_id; }

/// The second stream of environment `env_id` (episode events: load steps, resets).
constexpr std::uint64_t env_event_seed(std::uint64_t base, std::uint64_t env_id) {
  return env_seed(base, env_id) ^ 0x9e3779b97f4a7c15ULL;
}

/// The seeds of one acting process: its environment base and its exploration stream.
struct ProcessSeeds {
  std::uint64_t env_base = 0;
  std::uint64_t exploration = 0;
};

/// The local trainer's seeds; `resumed_env_steps` is 0 for a fresh run.
constexpr ProcessSeeds local_seeds(std::uint64_t run_seed, std::uint64_t resumed_env_steps) {
  return {run_seed + resumed_env_steps, run_seed ^ 0xabcdefULL};
}

/// Actor `actor_index`'s seeds (index >= 0).
constexpr ProcessSeeds actor_seeds(std::uint64_t run_seed, int actor_index) {
  const std::uint64_t base = run_seed + 1'000'003ULL * static_cast<std::uint64_t>(actor_index + 1);
  return {base, base ^ 0x5bd1e995ULL};
}

}  // namespace buckrl::util
