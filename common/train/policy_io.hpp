#pragma once
/// Loading a trained policy from a checkpoint: the checkpoint carries its resolved config, so
/// the observation, action space and architecture are rebuilt exactly as trained.

#include <memory>
#include <string>
#include <vector>

#include "config/run_config.hpp"
#include "rl/policy.hpp"

namespace buckrl::train {

/// Throws std::runtime_error (corrupt, truncated, mismatched file) or config::ConfigError
/// (its embedded config is refused), naming the path.
std::unique_ptr<rl::DqnPolicy> load_policy(const std::string& checkpoint_path,
                                           std::string name = "dqn");

/// The checkpoint's MDP with action `a` always taken, named "hold:A" as `-c hold:A:CHECKPOINT`
/// names it. Throws as load_policy, and std::out_of_range ("the checkpoint has N actions")
/// when `a` is not one of its actions.
std::unique_ptr<rl::DqnPolicy> held_policy(const std::string& checkpoint_path, int a);

/// The laws a policy of this checkpoint supervises, each as the checkpoint's MDP with that
/// action held and named "hold:A" (as `-c hold:A:CHECKPOINT`): the cascade law's action and
/// the toc action (rl::ActionSpace::law_action, toc_action), those the MDP has; empty for an
/// MDP with neither (the paper's). What learning adds is the policy against them. Throws as
/// load_policy; blocks to read the file.
std::vector<std::unique_ptr<rl::DqnPolicy>> held_laws(const std::string& checkpoint_path);

/// The greedy controller of `critic` (a copy of it) under config `c`'s observation and actions.
std::unique_ptr<rl::DqnPolicy> greedy_policy(const config::RunConfig& c, const rl::Critic& critic,
                                             std::string name = "dqn");

/// The resolved config embedded in a checkpoint.
config::RunConfig checkpoint_config(const std::string& checkpoint_path);

}  // namespace buckrl::train
