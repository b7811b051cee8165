#pragma once
/// Loading a run config with SECTION.KEY=VALUE overrides, shared by the CLI and the services.

#include <string>
#include <vector>

#include "config/run_config.hpp"

namespace buckrl::service {

/// Applies SECTION.KEY=VALUE to a parsed document (integer, number, true/false, [array] or
/// string). Throws config::ConfigError naming the override.
void apply_override(toml::table& doc, const std::string& kv);

/// Loads `path` (the default config if empty) with `sets` applied; throws config::ConfigError.
config::RunConfig load_config(const std::string& path, const std::vector<std::string>& sets);

}  // namespace buckrl::service
