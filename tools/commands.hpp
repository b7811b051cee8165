#pragma once
/// The `buckrl` command as a table: one entry per subcommand, one file per subcommand in
/// tools/commands/ holding its options and its handler. To add a command, write
/// tools/commands/NAME.cpp with `Handler add_NAME(CLI::App&)`, declare it below and add a row
/// to commands() in tools/commands.cpp.

#include <CLI/CLI.hpp>
#include <functional>
#include <span>

namespace buckrl::tools {

/// Runs a parsed subcommand: returns its exit code (0 ok, 1 failed, 2 bad input, 3 a run
/// collapsed) or throws what process::run_guarded maps to one.
using Handler = std::function<int()>;

/// A subcommand: `add` declares its options on `sub` (bound to storage the handler owns) and
/// returns the handler to call once the command line parsed.
struct Command {
  const char* name;
  const char* summary;
  Handler (*add)(CLI::App& sub);
};

/// Every subcommand, in the order `buckrl --help` lists them.
std::span<const Command> commands();

Handler add_eval(CLI::App& sub);
Handler add_train(CLI::App& sub);
Handler add_robustness(CLI::App& sub);
Handler add_tune(CLI::App& sub);
Handler add_export(CLI::App& sub);
Handler add_report(CLI::App& sub);
Handler add_scenarios(CLI::App& sub);
Handler add_plants(CLI::App& sub);
Handler add_config(CLI::App& sub);
Handler add_security(CLI::App& sub);
Handler add_monitor(CLI::App& sub);

}  // namespace buckrl::tools
