// buckrl config keys | show: every run-config key with its unit and range, or a config
// resolved with its MDP fingerprint.
#include <fmt/format.h>

#include <memory>

#include "config/run_config.hpp"
#include "tools/commands.hpp"

namespace buckrl::tools {

namespace {

struct ConfigArgs {
  std::string what, path;
  std::vector<std::string> sets;
};

int run_config(const ConfigArgs& a) {
  if (a.what == "keys") {
    fmt::print("{}", config::key_reference());
    return 0;
  }
  const config::RunConfig c = config::load_run_config(a.path, a.sets);
  fmt::print("{}# mdp fingerprint {:016x}\n", config::to_toml(c), config::mdp_fingerprint(c));
  return 0;
}

}  // namespace

Handler add_config(CLI::App& cf) {
  auto a = std::make_shared<ConfigArgs>();
  cf.add_option("what", a->what, "keys or show")
      ->required()
      ->check(CLI::IsMember({"keys", "show"}));
  cf.add_option("--config", a->path, "show: the config (default: deploy/configs/default.toml)");
  cf.add_option("--set", a->sets, "show: override a key, e.g. --set dqn.lr=1e-4");
  return [a] { return run_config(*a); };
}

}  // namespace buckrl::tools
