#pragma once
/// Loading a trained policy from a checkpoint: the checkpoint carries its resolved config, so
/// the observation, action space and architecture are rebuilt exactly as trained.

#include <memory>
#include <string>

#include "config/run_config.hpp"
#include "rl/policy.hpp"

namespace buckrl::train {

/// Throws std::runtime_error (corrupt, truncated, mismatched file) or config::ConfigError
/// (its embedded config is refused), naming the path.
std::unique_ptr<rl::DqnPolicy> load_policy(const std::string& checkpoint_path,
                                           std::string name = "dqn");

/// The greedy controller of `critic` (a copy of it) under config `c`'s observation and actions.
std::unique_ptr<rl::DqnPolicy> greedy_policy(const config::RunConfig& c, const rl::Critic& critic,
                                             std::string name = "dqn");

/// The resolved config embedded in a checkpoint.
config::RunConfig checkpoint_config(const std::string& checkpoint_path);

}  // namespace buckrl::train
