// buckrl scenarios: the scenario files in deploy/scenarios with their descriptions.
#include <fmt/format.h>

#include "eval/scenario.hpp"
#include "tools/commands.hpp"

namespace buckrl::tools {

Handler add_scenarios(CLI::App&) {
  return [] {
    fmt::print("scenarios in {}:\n", eval::scenario_dir());
    for (const auto& n : eval::list_scenarios()) {
      const eval::Scenario s = eval::load_scenario(n);
      fmt::print("  {:<22} {}\n", n, s.description);
    }
    return 0;
  };
}

}  // namespace buckrl::tools
