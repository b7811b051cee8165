#pragma once
/// Command-line pieces shared by buckrl-actor, buckrl-learner and the launcher.

#include <CLI/CLI.hpp>
#include <functional>
#include <string>

#include "service/process.hpp"

namespace buckrl::service {

/// --config, --set, --run-id, --domain, --peers, --interface.
void add_service_options(CLI::App& app, ServiceOptions& o);

/// Runs `body`, mapping bad input (config, checkpoint, CLI) to exit 2 and other failures
/// (DDS, I/O) to exit 1, each with a message prefixed by `program`.
int run_guarded(const char* program, const std::function<int()>& body);

}  // namespace buckrl::service
