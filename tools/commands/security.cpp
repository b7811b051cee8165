// buckrl security init DIR: a DDS Security keystore (service/security.hpp).
#include "security/security.hpp"

#include <fmt/format.h>

#include <memory>

#include "tools/commands.hpp"

namespace buckrl::tools {

namespace {

struct SecurityArgs {
  std::string what, dir;
  int days = 365;
  bool if_missing = false;
};

int run_security(const SecurityArgs& a) {
  if (!security::init_keystore(a.dir, a.days, a.if_missing)) {
    fmt::print("keystore in {} kept: it checks for every role\n", a.dir);
    return 0;
  }
  fmt::print("keystore in {}: identity and permissions CAs, roles {}; pass --security {}\n", a.dir,
             "learner, actor, monitor", a.dir);
  return 0;
}

}  // namespace

Handler add_security(CLI::App& se) {
  auto a = std::make_shared<SecurityArgs>();
  se.add_option("what", a->what, "init")->required()->check(CLI::IsMember({"init"}));
  se.add_option("dir", a->dir, "the keystore folder (new)")->required();
  se.add_option("--days", a->days, "certificate validity")
      ->capture_default_str()
      ->check(CLI::Range(1, 36500));
  se.add_flag("--if-missing", a->if_missing,
              "keep a keystore already there (checked for every role) instead of refusing");
  return [a] { return run_security(*a); };
}

}  // namespace buckrl::tools
