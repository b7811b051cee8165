#pragma once
/// The run configuration file (`deploy/configs/*.toml`): nominal plant, randomized plant space
/// and seeds. Validated once at load; later sections (learning, transport) extend it.

#include <toml++/toml.h>

#include <cstdint>
#include <string>
#include <vector>

#include "config/paths.hpp"
#include "rl/converter_env.hpp"
#include "rl/critic.hpp"
#include "rl/dqn.hpp"
#include "rl/mdp.hpp"
#include "rl/replay.hpp"
#include "sim/plant.hpp"
#include "sim/plant_sampler.hpp"

namespace buckrl::config {

/// Network section: the critic architecture before the MDP fixes its input and output sizes.
struct NetworkConfig {
  rl::CriticKind kind = rl::CriticKind::kPaper;
  std::vector<int> hidden{4, 8};  ///< Paper: [M, N] (P = N), Table II's M=4, N=8, P=8.
};

/// The training loop ([train]).
struct TrainConfig {
  std::uint64_t total_env_steps = 2'000'000;  ///< Stop after this many agent steps (all lanes).
  double time_limit_s = 0.0;                  ///< Wall-clock stop; 0 = none.
  std::uint64_t min_replay = 10'000;          ///< No updates before the replay holds this many.
  int batch_size = 256;                       ///< Table II.
  /// Rate limiter: gradient updates per inserted transition (Reverb's samples per insert is
  /// this times batch_size).
  double updates_per_insert = 0.0625;
  double epsilon_start = 1.0;
  double epsilon_end = 0.1;  ///< Table II's epsilon.
  std::uint64_t epsilon_decay_steps = 500'000;
  std::uint64_t log_every_steps = 50'000;
  /// With the replay in every checkpoint (70 MB per million transitions), about once per
  /// 10-15 s of training at the default's 7-10 k updates/s.
  std::uint64_t checkpoint_every_updates = 100'000;
  /// Keep the replay in policy.ckpt, so a resume restores it (about 70 MB per million
  /// transitions; periodic checkpoints are written in a background thread).
  bool checkpoint_replay = true;
  /// weights.ckpt (weights, Adam state and counters; no replay) every this many seconds of
  /// training, so a learner killed with -9 loses at most that much; a resume takes it when it
  /// is newer than the checkpoint named. 0 = off.
  double weights_every_s = 5.0;
  /// Checkpoint selection: every this many updates the greedy policy runs the validation
  /// scenarios (switched model, RK4) and the best so far is kept as best.ckpt. 0 = off.
  std::uint64_t validate_every_updates = 10'000;
  std::vector<std::string> validation_scenarios{"val-mixed-a", "val-mixed-b", "val-startup-c",
                                                "val-step-d",  "val-step-e",  "val-step-f"};
  /// The baseline validation counts losses against (a controller name, -c NAME).
  std::string strongest_baseline = "pi-tuned";
  /// Noise streams each validation scenario runs on (platform seed + 0 .. n-1): losses are
  /// counted over them as `eval --noise-seeds` counts them, the IAE is their mean. Only a
  /// platform with noise needs more than 1.
  int validation_noise_seeds = 1;
};

struct RunConfig {
  std::string file;
  std::uint64_t seed = 1;        ///< The run's seed; every stream derives from it (util/seeds.hpp).
  double vref_v = 100.0;         ///< Voltage reference (V).
  double p_cpl_w = 300.0;        ///< Nominal CPL power (W).
  sim::PlantParams plant;        ///< Nominal plant (Table I by default).
  sim::PlatformConfig platform;  ///< The nominal digital platform (ideal by default).
  sim::PlantRanges randomize;    ///< Ranges sampled per episode.
  rl::EnvConfig env;
  rl::ObservationConfig observation;
  rl::ActionConfig actions = rl::ActionConfig::paper_carrier();
  rl::RewardConfig reward;
  NetworkConfig network;
  rl::DqnConfig dqn;
  rl::ReplayConfig replay;
  TrainConfig train;
};

/// The resolved config as TOML: every key with its value, loadable by load_run_config.
std::string to_toml(const RunConfig& c);
/// Every key of a run config, one line each: section.key, unit, allowed values, meaning.
std::string key_reference();
/// The critic architecture that `c` implies (observation size, action count).
rl::Architecture architecture(const RunConfig& c);
/// FNV-1a of what defines the MDP beyond its sizes: the [observation], [actions] and [reward]
/// sections, run.vref_v, env.periods_per_step and the switching frequency. Actors and the
/// learner refuse each other's samples when it differs: the same shapes can hide another MDP
/// (e.g. a constant against a feedback carrier). Plant ranges may differ between actors.
std::uint64_t mdp_fingerprint(const RunConfig& c);

/// Sections: [run] seed, vref_v, p_cpl_w; [plant]; [platform]; [randomize]; [env]; [observation];
/// [actions]; [reward]; [network]; [dqn]; [replay]; [train]. Throws ConfigError naming the
/// file, key and reason for any unknown key or bad value.
RunConfig parse_run_config(const toml::table& doc, const std::string& file);

/// Whether `c` models the power stage's parasitics: a nonzero nominal one or a [randomize]
/// range for one. Validation, the run folder's evaluations and robustness then run them.
bool models_parasitics(const RunConfig& c);
/// Whether `c` models a digital platform: a non-ideal [platform] or a [randomize.platform] range.
bool models_platform(const RunConfig& c);
RunConfig load_run_config(const std::string& path);
/// `path` (the default config if empty) with SECTION.KEY=VALUE overrides applied in order
/// (config::apply_override) before validation. Throws ConfigError naming the file or override.
RunConfig load_run_config(const std::string& path, const std::vector<std::string>& sets);

}  // namespace buckrl::config
