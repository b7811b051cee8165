#pragma once
/// `buckrl train`: one learner and N actor processes on this host, one progress display from
/// their DDS statistics, Ctrl-C forwarded, dead actors restarted (a bounded number of times),
/// children that die with it, and the evaluation against the PI at the end.

#include <string>
#include <vector>

#include "process/process.hpp"

namespace buckrl::tools {

struct LaunchOptions {
  process::ServiceOptions service;
  int num_actors = 2;
  std::string run_dir;
  bool evaluate = true;
  bool quiet = false;
  double time_limit_s = 0.0;  ///< 0 = train.time_limit_s / total_env_steps decide.
  std::string resume;         ///< Checkpoint the learner resumes from (empty = a fresh run).
  /// The actors' CPU priority (buckrl-actor --priority): idle leaves them only the CPU nobody
  /// else wants, so on a host busy with other work they stall; low or normal share it.
  std::string actor_priority = "idle";
};

int launch_training(const LaunchOptions& o);

/// Directory of the running executable (where buckrl-learner and buckrl-actor are built).
std::string executable_dir();

}  // namespace buckrl::tools
