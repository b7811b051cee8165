#include "security/security.hpp"

#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <map>
#include <stdexcept>

#include "config/toml_reader.hpp"
#include "transport/dds.hpp"
#include "transport/topics.hpp"

namespace buckrl::security {

namespace fs = std::filesystem;

namespace {

/// Runs a shell command quietly; its output goes to `log`. False on a non-zero exit.
bool run(const std::string& cmd, const fs::path& log) {
  return std::system(fmt::format("{} >>'{}' 2>&1", cmd, log.string()).c_str()) == 0;
}

void must(const std::string& cmd, const fs::path& log, const std::string& step) {
  if (!run(cmd, log))
    throw std::runtime_error(
        fmt::format("security init: {} failed (openssl output in {})", step, log.string()));
}

std::string topic_list(const std::vector<const char*>& topics) {
  std::string s;
  for (const char* t : topics) s += fmt::format("<topic>{}</topic>", t);
  return s;
}

std::string rule(const char* kind, const std::vector<const char*>& topics) {
  if (topics.empty()) return "";
  return fmt::format(
      "        <{0}><topics>{1}</topics><partitions><partition>buckrl.*</partition></partitions>"
      "</{0}>\n",
      kind, topic_list(topics));
}

std::string governance() {
  return R"(<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      <domains><id_range><min>0</min><max>230</max></id_range></domains>
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>SIGN</discovery_protection_kind>
      <liveliness_protection_kind>SIGN</liveliness_protection_kind>
      <rtps_protection_kind>NONE</rtps_protection_kind>
      <topic_access_rules>
        <topic_rule>
          <topic_expression>*</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>NONE</metadata_protection_kind>
          <data_protection_kind>ENCRYPT</data_protection_kind>
        </topic_rule>
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
)";
}

// Every buckrl topic: every process creates them all (transport::Topics).
std::vector<const char*> topic_names() {
  using namespace transport;
  return {TopicTraits<buckrl_msg_Weights>::name,    TopicTraits<buckrl_msg_TransitionBatch>::name,
          TopicTraits<buckrl_msg_ActorStats>::name, TopicTraits<buckrl_msg_LearnerStats>::name,
          TopicTraits<buckrl_msg_EvalResult>::name, TopicTraits<buckrl_msg_Join>::name,
          TopicTraits<buckrl_msg_Assignment>::name};
}

std::string permissions(const std::string& role, const std::string& subject, int valid_days) {
  using namespace transport;
  const char* w = TopicTraits<buckrl_msg_Weights>::name;
  const char* b = TopicTraits<buckrl_msg_TransitionBatch>::name;
  const char* as = TopicTraits<buckrl_msg_ActorStats>::name;
  const char* ls = TopicTraits<buckrl_msg_LearnerStats>::name;
  const char* ev = TopicTraits<buckrl_msg_EvalResult>::name;
  const char* jn = TopicTraits<buckrl_msg_Join>::name;
  const char* asg = TopicTraits<buckrl_msg_Assignment>::name;
  std::vector<const char*> pub, sub;
  if (role == "learner") pub = {w, ls, ev, asg}, sub = {b, as, jn};
  // Every process creates every buckrl topic (transport::Topics), which needs a rule on each.
  if (role == "actor") pub = {b, as, jn}, sub = {w, ls, ev, asg};
  if (role == "monitor") sub = topic_names();
  const std::time_t now = std::time(nullptr);
  std::tm utc{};
  gmtime_r(&now, &utc);
  const int until_year = 1900 + utc.tm_year + valid_days / 365 + 1;
  return fmt::format(R"(<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name="buckrl_{0}">
      <subject_name>{1}</subject_name>
      <validity><not_before>2020-01-01T00:00:00</not_before><not_after>{2}-01-01T00:00:00</not_after></validity>
      <allow_rule>
        <domains><id_range><min>0</min><max>230</max></id_range></domains>
{3}{4}      </allow_rule>
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
)",
                     role, subject, until_year, rule("publish", pub), rule("subscribe", sub));
}

std::string read_first_line(const fs::path& p) {
  std::ifstream f(p);
  std::string line;
  std::getline(f, line);
  return line;
}

}  // namespace

bool init_keystore(const std::string& dir_in, int valid_days, bool if_missing) {
  if (valid_days < 1 || valid_days > 36500)
    throw config::ConfigError("security init: --days must be in [1, 36500]");
  const fs::path dir(dir_in);
  if (if_missing && fs::exists(dir / "identity_ca.pem")) {
    for (const auto& role : security_roles())
      if (auto e = check_keystore(dir_in, role); !e.empty())
        throw config::ConfigError("security init --if-missing: " + e);
    return false;
  }
  if (fs::exists(dir / "identity_ca.pem"))
    throw config::ConfigError(
        fmt::format("security init: {} already holds a keystore; choose another folder", dir_in));
  fs::create_directories(dir);
  const fs::path log = dir / "openssl.log";
  const std::string d = dir.string();
  const auto key = [&](const std::string& name) {
    must(fmt::format("openssl ecparam -name prime256v1 -genkey -noout -out '{}/{}'", d, name), log,
         "key " + name);
    fs::permissions(dir / name, fs::perms::owner_read | fs::perms::owner_write);
  };
  for (const char* ca : {"identity_ca", "permissions_ca"}) {
    key(fmt::format("{}_key.pem", ca));
    must(fmt::format("openssl req -x509 -new -key '{0}/{1}_key.pem' -sha256 -days {2} -subj "
                     "'/O=buckrl/CN=buckrl {1}' -out '{0}/{1}.pem'",
                     d, ca, valid_days),
         log, ca);
  }
  std::ofstream(dir / "governance.xml") << governance();
  const auto sign = [&](const std::string& xml, const std::string& p7s) {
    must(fmt::format("openssl smime -sign -in '{0}/{1}' -text -out '{0}/{2}' -signer "
                     "'{0}/permissions_ca.pem' -inkey '{0}/permissions_ca_key.pem' -md sha256",
                     d, xml, p7s),
         log, "signing " + xml);
  };
  sign("governance.xml", "governance.p7s");
  for (const std::string& role : security_roles()) {
    key(role + "_key.pem");
    must(fmt::format("openssl req -new -key '{0}/{1}_key.pem' -sha256 -subj '/O=buckrl/CN={1}' "
                     "-out '{0}/{1}.csr'",
                     d, role),
         log, role + " request");
    must(fmt::format("openssl x509 -req -in '{0}/{1}.csr' -CA '{0}/identity_ca.pem' -CAkey "
                     "'{0}/identity_ca_key.pem' -CAcreateserial -sha256 -days {2} -out "
                     "'{0}/{1}_cert.pem'",
                     d, role, valid_days),
         log, role + " certificate");
    fs::remove(dir / (role + ".csr"));
    must(fmt::format("(openssl x509 -noout -subject -nameopt RFC2253 -in '{0}/{1}_cert.pem' > "
                     "'{0}/{1}.subject')",
                     d, role),
         log, role + " subject");
    std::string subject = read_first_line(dir / (role + ".subject"));
    fs::remove(dir / (role + ".subject"));
    if (subject.starts_with("subject=")) subject = subject.substr(8);
    std::ofstream(dir / ("permissions_" + role + ".xml")) << permissions(role, subject, valid_days);
    sign("permissions_" + role + ".xml", "permissions_" + role + ".p7s");
  }
  return true;
}

namespace {

// What `cmd` printed (stdout and stderr), and whether it succeeded.
bool run_reading(const std::string& cmd, const fs::path& log, std::string& output) {
  fs::remove(log);
  const bool r = run(cmd, log);
  std::ifstream in(log);
  output.assign(std::istreambuf_iterator<char>(in), {});
  fs::remove(log);
  return r;
}

// Why the identity certificate `cert` is refused, or empty: expired, not valid yet (this
// host's clock behind the issuer's), or not signed by the identity CA `ca`.
std::string certificate_problem(const std::string& ca, const std::string& cert,
                                const fs::path& log) {
  std::string out;
  // Expiry first: `openssl verify` fails an expired certificate too, for another reason.
  if (!run_reading(fmt::format("openssl x509 -checkend 0 -noout -in '{}'", cert), log, out))
    return fmt::format("{}: the certificate has expired", cert);
  if (run_reading(fmt::format("openssl verify -CAfile '{}' '{}'", ca, cert), log, out)) return {};
  if (out.find("not yet valid") != std::string::npos) {
    std::string start;
    run_reading(fmt::format("openssl x509 -noout -startdate -in '{}'", cert), log, start);
    while (!start.empty() && std::isspace(static_cast<unsigned char>(start.back())))
      start.pop_back();
    return fmt::format(
        "{}: the certificate is not valid yet ({}): is this host's clock behind the issuer's?",
        cert, start);
  }
  return fmt::format("{}: not signed by the identity CA {}", cert, ca);
}

}  // namespace

std::string check_keystore(const std::string& dir, const std::string& role) {
  if (std::find(security_roles().begin(), security_roles().end(), role) == security_roles().end())
    return fmt::format("unknown security role \"{}\"", role);
  const std::vector<std::string> f = transport::security_files(dir, role);
  for (const std::string& file : f) {
    std::ifstream in(file);
    if (!in)
      return fmt::format("{}: missing or unreadable (make a keystore with `buckrl security init`)",
                         file);
  }
  const fs::path log =
      fs::temp_directory_path() / fmt::format("buckrl-security-{}.log", ::getpid());
  auto ok = [&](const std::string& cmd) {
    std::string ignored;
    return run_reading(cmd, log, ignored);
  };
  if (std::string why = certificate_problem(f[0], f[1], log); !why.empty()) return why;
  for (const std::string& doc : {f[4], f[5]})
    if (!ok(fmt::format("openssl smime -verify -in '{}' -CAfile '{}' -out /dev/null", doc, f[3])))
      return fmt::format("{}: not signed by the permissions CA {}", doc, f[3]);
  // A keystore made before a topic existed would fail at its first endpoint with a bare
  // NOT_ALLOWED_BY_SECURITY: name the file instead.
  std::ifstream perms_in(f[5]);
  const std::string perms(std::istreambuf_iterator<char>(perms_in), {});
  for (const char* topic : topic_names())
    if (perms.find(topic) == std::string::npos)
      return fmt::format(
          "{}: names no rule for topic {} (made by an older buckrl?): make a new keystore with "
          "`buckrl security init`",
          f[5], topic);
  return {};
}

void require_keystore(const transport::NetworkConfig& net) {
  if (net.security_dir.empty()) return;
  if (auto e = check_keystore(net.security_dir, net.security_role); !e.empty())
    throw config::ConfigError("--security: " + e);
}

}  // namespace buckrl::security
