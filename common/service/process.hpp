#pragma once
/// What the actor and learner processes share: options common to both, signal handling, and
/// the host name and pid they report.

#include <atomic>
#include <cstdint>
#include <string>
#include <vector>

#include "transport/dds.hpp"

namespace buckrl::service {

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

}  // namespace buckrl::service
