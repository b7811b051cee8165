#pragma once
/// Command-line pieces shared by buckrl-actor, buckrl-learner and the launcher.

#include <CLI/CLI.hpp>
#include <functional>
#include <optional>
#include <string>

#include "process/process.hpp"

namespace buckrl::process {

/// Refuses a --peers entry transport::validate_peer refuses (empty, malformed, unresolvable).
CLI::Validator peer_validator();

/// --domain, --peers, --interface, --multicast and --security (documented as `security_doc`)
/// into `o`: every process that joins a run's domain takes these.
void add_network_options(CLI::App& app, ServiceOptions& o, const std::string& security_doc);

/// --config, --set, --run-id and the network options.
void add_service_options(CLI::App& app, ServiceOptions& o);

/// Parses the command line; on --help returns 0, on a bad option prints CLI11's message and
/// returns 2 (the exit code of bad input); nullopt when the program should go on.
std::optional<int> parse_cli(CLI::App& app, int argc, char** argv);

/// A number in [lo, hi] (NaN and infinities refused, unlike CLI::Range); the message names
/// the range as written here.
CLI::Validator finite_in(double lo, double hi);

/// A duration option in seconds, its default shown, refused unless in [0, 1e7].
CLI::Option* add_seconds(CLI::App& app, const std::string& name, double& value,
                         const std::string& doc);

/// Runs `body`, mapping bad input (config, checkpoint, CLI) to exit 2 and other failures
/// (DDS, I/O) to exit 1, each with a message prefixed by `program`.
int run_guarded(const char* program, const std::function<int()>& body);

}  // namespace buckrl::process
