#pragma once
/// What the actor and learner processes share: options common to both, signal handling, and
/// the host name and pid they report.

#include <sys/types.h>

#include <atomic>
#include <cstdint>
#include <string>
#include <vector>

#include "transport/dds.hpp"

namespace buckrl::process {

struct ServiceOptions {
  std::string config;             ///< Run config file; empty = the default config.
  std::vector<std::string> sets;  ///< SECTION.KEY=VALUE overrides.
  std::string run_id = "default";
  std::uint32_t domain = 0;
  transport::NetworkConfig net;
};

/// SIGINT/SIGTERM set this flag; loops poll it.
std::atomic<bool>& stop_flag();
void install_signal_handlers();
std::string host_name();

/// The environment variable by which `buckrl train` tells its children its pid.
inline constexpr const char* kParentPidEnv = "BUCKRL_PARENT_PID";
/// When kParentPidEnv is set (by the launcher): this process gets SIGTERM (a clean stop, with
/// the learner's final checkpoint) when that parent dies, even by kill -9. Call after
/// install_signal_handlers.
void die_with_parent();

/// Starts `args` (args[0] a path, not searched) with stdout and stderr going to the file
/// `log` (appended to, or truncated); returns its pid. Throws std::runtime_error naming the
/// program when it cannot be started.
pid_t spawn_logged(const std::vector<std::string>& args, const std::string& log, bool append);

}  // namespace buckrl::process
