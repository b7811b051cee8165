#include "tools/commands.hpp"

#include <array>

namespace buckrl::tools {

std::span<const Command> commands() {
  static constexpr std::array<Command, 11> kCommands{{
      {"eval", "score controllers on a scenario (metrics, bound ratios, plots)", add_eval},
      {"scenarios", "list the scenarios", add_scenarios},
      {"plants", "draw plants from a config's randomized plant space", add_plants},
      {"robustness",
       "every controller against the PI and the strongest baseline on plants of a plant space",
       add_robustness},
      {"tune", "search the double-loop PI's gains on the paper scenarios and a plant space",
       add_tune},
      {"monitor", "watch a running run: topics | echo TOPIC | hz TOPIC | stats | health",
       add_monitor},
      {"security", "init DIR: a DDS Security keystore (CAs, role certificates, signed permissions)",
       add_security},
      {"config", "keys: every run-config key with its unit and range | show: a config resolved",
       add_config},
      {"export", "a trained policy as C99 for a microcontroller (float32 and Q15), checked in C",
       add_export},
      {"report", "the paper's evaluation reproduced: one HTML page with its figures, trained here",
       add_report},
      {"train", "train a DQN controller and score it against the PI", add_train},
  }};
  return kCommands;
}

}  // namespace buckrl::tools
