#include "service/cli.hpp"

#include <fmt/format.h>

#include "config/toml_reader.hpp"
#include "rl/checkpoint.hpp"
#include "transport/dds.hpp"

namespace buckrl::service {

void add_service_options(CLI::App& app, ServiceOptions& o) {
  app.add_option("--config", o.config, "run configuration (default: deploy/configs/default.toml)");
  app.add_option("--set", o.sets, "override a config key: SECTION.KEY=VALUE");
  app.add_option("--run-id", o.run_id, "run id: runs with different ids never mix")
      ->capture_default_str();
  app.add_option("--domain", o.domain, "DDS domain id")
      ->capture_default_str()
      ->check(CLI::Range(0, 232));
  app.add_option("--peers", o.net.peers, "unicast discovery peers, e.g. --peers 10.0.0.1,10.0.0.2")
      ->delimiter(',');
  app.add_option("--interface", o.net.interface,
                 "network interface for DDS (default: loopback when no peers)");
}

int run_guarded(const char* program, const std::function<int()>& body) {
  try {
    return body();
  } catch (const config::ConfigError& e) {
    fmt::print(stderr, "{}: {}\n", program, e.what());
    return 2;
  } catch (const rl::CheckpointError& e) {
    fmt::print(stderr, "{}: {}\n", program, e.what());
    return 2;
  } catch (const transport::DdsError& e) {
    fmt::print(stderr, "{}: {}\n", program, e.what());
    return 1;
  } catch (const std::exception& e) {
    fmt::print(stderr, "{}: error: {}\n", program, e.what());
    return 1;
  }
}

}  // namespace buckrl::service
