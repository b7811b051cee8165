#pragma once
/// Command-line overrides, one parser for all of them: `--set SECTION.KEY=VALUE` on a run
/// config, `--set KEY=VALUE` on a scenario's plant. A value is an integer, a number,
/// true/false, a TOML [array] or else a string; an integer or a number must be one whole
/// (no "1-2" read as 1). Errors name the override as given. Thread-safe, no global state.

#include <toml++/toml.h>

#include <string>
#include <string_view>
#include <utility>

namespace buckrl::config {

/// Splits "KEY=VALUE" at the first '='. Returns "" or what is wrong ("expected KEY=VALUE").
std::string split_override(std::string_view text, std::string& key, std::string& value);

/// Applies "SECTION.KEY=VALUE" to `doc` (the section is created if absent). Throws
/// config::ConfigError naming the override: no '=' or '.', a section that is not a table, an
/// array that is not TOML.
void apply_override(toml::table& doc, const std::string& kv);

/// Parses "KEY=VALUE" with a numeric value into `out`. Returns "" or what is wrong.
std::string parse_number_override(std::string_view text, std::pair<std::string, double>& out);

}  // namespace buckrl::config
