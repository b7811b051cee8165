// buckrl monitor: attach to a running run's DDS topics (tools/monitor.hpp).
#include "tools/monitor.hpp"

#include <memory>

#include "process/cli.hpp"
#include "tools/commands.hpp"

namespace buckrl::tools {

Handler add_monitor(CLI::App& mon) {
  auto mo = std::make_shared<MonitorOptions>();
  mon.add_option("command", mo->command,
                 "topics, echo, hz, stats, or health (exit 0 once the learner ingests: a "
                 "container healthcheck)")
      ->required();
  mon.add_option("topic", mo->topic,
                 "for echo and hz: weights, transitions, actor_stats, learner_stats, eval, join, "
                 "assignment");
  mon.add_option("--run-id", mo->service.run_id, "the run to attach to")->required();
  process::add_network_options(mon, mo->service,
                               "DDS Security keystore (its monitor role: reads only)");
  mon.add_option("--duration", mo->duration_s,
                 "stop after this many seconds (topics: discovery time, default 2; health: "
                 "wait at most, default 10)")
      ->check(process::finite_in(0, 1e7));
  mon.add_option("-n,--count", mo->count, "echo: stop after this many samples")
      ->check(CLI::NonNegativeNumber);
  mon.add_flag("--full", mo->full, "echo: whole arrays instead of summaries");
  mon.add_flag("--json", mo->json, "topics: JSON");
  return [mo] {
    process::install_signal_handlers();
    return run_monitor(*mo);
  };
}

}  // namespace buckrl::tools
