#pragma once
/// `buckrl monitor`: attach to any running run given its domain and run id, like `ros2 topic`.
///   topics         participants (host, pid, process), publications and subscriptions
///   echo TOPIC     samples as JSON lines
///   hz TOPIC       sample rate and bandwidth
///   stats          live dashboard of the learner and each actor

#include <string>

#include "process/process.hpp"

namespace buckrl::tools {

struct MonitorOptions {
  process::ServiceOptions service;
  std::string command;  ///< topics | echo | hz | stats
  std::string topic;    ///< for echo / hz: weights, transitions, actor_stats, learner_stats, eval
  double duration_s = 0.0;  ///< Stop after this long (0 = until Ctrl-C; topics: 2 s of discovery).
  int count = 0;            ///< echo: stop after this many samples (0 = no limit).
  bool full = false;        ///< echo: print whole arrays.
  bool json = false;        ///< topics: JSON instead of a table.
};

int run_monitor(const MonitorOptions& o);

}  // namespace buckrl::tools
