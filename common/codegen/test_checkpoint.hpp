#pragma once
/// Checkpoints for the codegen tests: an untrained policy of any MDP the config describes.

#include <filesystem>
#include <string>
#include <vector>

#include "config/run_config.hpp"
#include "rl/checkpoint.hpp"
#include "rl/dqn.hpp"
#include "train/trainer.hpp"

namespace buckrl::codegen {

/// The default run config (or deploy/configs/`file`) with `sets` applied.
inline config::RunConfig default_config(const std::vector<std::string>& sets = {},
                                        const std::string& file = "") {
  namespace fs = std::filesystem;
  return config::load_run_config(
      file.empty() ? config::default_config_path()
                   : (fs::path(config::default_config_path()).parent_path() / file).string(),
      sets);
}

/// A checkpoint of `c` with freshly initialized (untrained) weights from `seed`, in `dir`.
inline std::string random_checkpoint(const config::RunConfig& c, const std::string& dir,
                                     std::uint64_t seed) {
  const rl::ActionSpace actions(c.actions);
  rl::Dqn dqn(c.dqn, rl::make_critic(config::architecture(c), actions.features(), seed));
  rl::CheckpointMeta m;
  m.config_toml = config::to_toml(c);
  const std::string path = (std::filesystem::path(dir) / "random.ckpt").string();
  rl::save_checkpoint(path, dqn, m, nullptr);
  return path;
}

/// The best checkpoint of a short local training run of the default config in `dir`/run
/// (400k env steps, about 8 s on one core): a policy that regulates the paper scenarios.
inline std::string trained_checkpoint(const std::string& dir) {
  config::RunConfig c = default_config();
  c.train.total_env_steps = 400'000;
  c.train.epsilon_decay_steps = 200'000;
  c.train.validate_every_updates = 5000;
  c.train.checkpoint_every_updates = 0;
  train::TrainOptions o;
  o.run_dir = dir + "/run";
  o.quiet = true;
  o.evaluate = false;
  return train::train_local(c, o).best_checkpoint;
}

}  // namespace buckrl::codegen
