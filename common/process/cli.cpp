#include "process/cli.hpp"

#include <fmt/format.h>

#include <cmath>

#include "config/toml_reader.hpp"
#include "rl/checkpoint.hpp"
#include "transport/dds.hpp"

namespace buckrl::process {

CLI::Validator peer_validator() {
  // CLI11's validators speak strings: "" is accepted.
  return CLI::Validator([](std::string& p) { return transport::validate_peer(p).message(); },
                        "ADDRESS|HOST");
}

void add_network_options(CLI::App& app, ServiceOptions& o, const std::string& security_doc) {
  app.add_option("--domain", o.domain, "DDS domain id")
      ->capture_default_str()
      ->check(CLI::Range(0, 232));
  app.add_option("--peers", o.net.peers, "unicast discovery peers, e.g. --peers 10.0.0.1,10.0.0.2")
      ->delimiter(',')
      ->check(peer_validator());
  app.add_option("--interface", o.net.interface,
                 "network interface for DDS (default: loopback when no peers)")
      ->check(
          CLI::Validator([](std::string& i) { return transport::validate_interface(i).message(); },
                         "NAME|ADDRESS"));
  app.add_flag("--multicast", o.net.multicast,
               "discover and send over multicast on the network (a docker bridge, a LAN): one "
               "weights packet reaches every actor of a host; default interface: Cyclone's choice");
  app.add_option("--spdp-interval", o.net.spdp_interval_s,
                 "seconds between DDS participant announcements with --peers or --interface "
                 "(default: Cyclone's, about 8 s); 1 finds peers again within about a second "
                 "after a link cut")
      ->check(finite_in(0.0, 3600.0));
  app.add_option("--security", o.net.security_dir, security_doc);
  // The keystores' governance covers domains 0-230: Cyclone would refuse a higher one deep in
  // participant creation.
  app.callback([&o] {
    if (!o.net.security_dir.empty() && o.domain > transport::kSecuredDomainMax)
      throw CLI::ValidationError(
          "--domain", fmt::format("{} is outside the secured domains 0-{} (--security governs "
                                  "only those)",
                                  o.domain, transport::kSecuredDomainMax));
  });
}

void add_service_options(CLI::App& app, ServiceOptions& o) {
  app.add_option("--config", o.config, "run configuration (default: deploy/configs/default.toml)");
  app.add_option("--set", o.sets, "override a config key: SECTION.KEY=VALUE");
  app.add_option("--run-id", o.run_id, "run id: runs with different ids never mix")
      ->capture_default_str();
  add_network_options(app, o,
                      "DDS Security keystore (`buckrl security init DIR`): authenticated, access-"
                      "controlled, encrypted");
}

std::optional<int> parse_cli(CLI::App& app, int argc, char** argv) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  return std::nullopt;
}

CLI::Validator finite_in(double lo, double hi) {
  return CLI::Validator(
      [lo, hi](std::string& text) -> std::string {
        double v = 0.0;
        if (!CLI::detail::lexical_cast(text, v) || !std::isfinite(v) || v < lo || v > hi)
          return fmt::format("{} is not a number in [{:g}, {:g}]", text, lo, hi);
        return {};
      },
      fmt::format("in [{:g}, {:g}]", lo, hi));
}

CLI::Option* add_seconds(CLI::App& app, const std::string& name, double& value,
                         const std::string& doc) {
  return app.add_option(name, value, doc)->capture_default_str()->check(finite_in(0, 1e7));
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

}  // namespace buckrl::process
