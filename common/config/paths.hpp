#pragma once
/// Where buckrl's data lives: scenarios, configs and controller files. Thread-safe; reads the
/// environment on every call.

#include <string>
#include <vector>

namespace buckrl::config {

/// The data directory (scenarios/, configs/, controllers/): $BUCKRL_DATA_DIR if set, else the
/// source tree's deploy/ folder as configured at build time.
std::string data_dir();
/// The default run configuration: data_dir()/configs/default.toml.
std::string default_config_path();
/// The shipped scenarios' folder: data_dir()/scenarios.
std::string scenario_dir();
/// The path of scenario `name_or_path`: a path ending in .toml as given, else
/// scenario_dir()/NAME.toml; "" when that file does not exist.
std::string scenario_path(const std::string& name_or_path);
/// The shipped controller files' folder: data_dir()/controllers.
std::string controller_dir();
/// The path of the shipped controller file `name` (controller_dir()/NAME.toml), or "" when
/// there is none (a name with a path separator or a leading dot is none: it cannot reach
/// outside the folder).
std::string named_controller_path(const std::string& name);
/// The names (file stems) of the .toml files in `dir`, sorted; none if `dir` is unreadable.
std::vector<std::string> toml_names(const std::string& dir);

}  // namespace buckrl::config
