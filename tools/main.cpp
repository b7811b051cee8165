// buckrl: the user-facing command. Its subcommands are the table in tools/commands.cpp.
#include <CLI/CLI.hpp>
#include <vector>

#include "process/cli.hpp"
#include "tools/commands.hpp"

int main(int argc, char** argv) {
  using namespace buckrl;
  CLI::App app{"buckrl: learned voltage controllers for buck converters with constant power loads"};
  app.require_subcommand(1);
  app.set_help_all_flag("--help-all", "help for every subcommand");
  std::vector<std::pair<CLI::App*, tools::Handler>> handlers;
  for (const tools::Command& c : tools::commands()) {
    CLI::App* sub = app.add_subcommand(c.name, c.summary);
    handlers.emplace_back(sub, c.add(*sub));
  }
  if (const auto rc = process::parse_cli(app, argc, argv)) return *rc;
  return process::run_guarded("buckrl", [&] {
    for (auto& [sub, handler] : handlers)
      if (*sub) return handler();
    return 0;
  });
}
