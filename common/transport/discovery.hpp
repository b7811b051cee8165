#pragma once
/// What the DDS builtin topics say about a domain: participants (host, pid, process) and their
/// publications and subscriptions with partitions. For `buckrl monitor topics`.

#include <chrono>
#include <string>
#include <vector>

#include "transport/dds.hpp"

namespace buckrl::transport {

struct ParticipantInfo {
  std::string guid, host, pid, process, name;  ///< name: the userdata buckrl sets
};

struct EndpointInfo {
  std::string participant_guid, topic, type;
  std::vector<std::string> partitions;
  bool is_writer = false;
};

struct Discovery {
  std::vector<ParticipantInfo> participants;
  std::vector<EndpointInfo> endpoints;
};

/// Reads the builtin topics for `settle` (discovery needs a moment) and returns what is there.
Discovery discover(Participant& p, std::chrono::milliseconds settle);

}  // namespace buckrl::transport
