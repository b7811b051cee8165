#pragma once
/// DDS Security for a buckrl run: the keystore `buckrl security init DIR` writes, and the check
/// every process runs on it before joining the domain.
///
/// A keystore holds an identity CA and a permissions CA (EC prime256v1, SHA-256), a certificate
/// and key per role (learner, actor, monitor), a governance document (no unauthenticated
/// participants, join access control, discovery and liveliness signed, every topic's data
/// encrypted) and per-role permissions, both signed by the permissions CA (S/MIME):
///   learner  publishes weights, learner stats and evaluations; reads transitions, actor stats
///   actor    publishes transitions and actor stats; reads weights, learner stats, evaluations
///   monitor  reads every buckrl topic, publishes nothing (also the launcher's display)
/// Everything is made with the `openssl` command; the CA keys stay in the folder, 0600.

#include <string>
#include <vector>

#include "transport/dds.hpp"

namespace buckrl::security {

inline const std::vector<std::string>& security_roles() {
  static const std::vector<std::string> roles{"learner", "actor", "monitor"};
  return roles;
}

/// Writes a new keystore into `dir` (created; refused if it already holds one, unless
/// `if_missing`: then an existing keystore is checked for every role and kept), certificates
/// valid for `valid_days`. Returns whether it wrote one. Throws std::runtime_error naming the
/// step that failed, config::ConfigError for a bad existing keystore.
bool init_keystore(const std::string& dir, int valid_days, bool if_missing = false);

/// Why role `role` cannot join with keystore `dir`, or empty: a missing or unreadable file, a
/// certificate that is not the identity CA's or has expired, a governance or permissions
/// document not signed by the permissions CA. Names the file.
std::string check_keystore(const std::string& dir, const std::string& role);

/// When `net` has a keystore: check_keystore for its role, a refusal thrown as
/// config::ConfigError (exit 2). No-op with security off.
void require_keystore(const transport::NetworkConfig& net);

}  // namespace buckrl::security
