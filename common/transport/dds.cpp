#include "transport/dds.hpp"

#include <fmt/format.h>
#include <ifaddrs.h>
#include <net/if.h>
#include <netdb.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <mutex>

#include "transport/log_limiter.hpp"

namespace buckrl::transport {

DdsError::DdsError(const std::string& what, dds_return_t rc)
    : std::runtime_error(fmt::format("DDS: {} failed: {}", what, dds_strretcode(rc))), rc_(rc) {}

dds_return_t check(dds_return_t rc, const char* what) {
  if (rc < 0) throw DdsError(what, rc);
  return rc;
}

Qos::Qos() : qos_(dds_create_qos()) {
  if (!qos_) throw std::runtime_error("DDS: dds_create_qos returned null");
}
Qos::~Qos() { dds_delete_qos(qos_); }
Qos& Qos::reliable(std::chrono::nanoseconds max_blocking) {
  dds_qset_reliability(qos_, DDS_RELIABILITY_RELIABLE, to_dds(max_blocking));
  return *this;
}
Qos& Qos::best_effort() {
  dds_qset_reliability(qos_, DDS_RELIABILITY_BEST_EFFORT, 0);
  return *this;
}
Qos& Qos::keep_last(int depth) {
  dds_qset_history(qos_, DDS_HISTORY_KEEP_LAST, depth);
  return *this;
}
Qos& Qos::keep_all() {
  dds_qset_history(qos_, DDS_HISTORY_KEEP_ALL, DDS_LENGTH_UNLIMITED);
  return *this;
}
Qos& Qos::volatile_durability() {
  dds_qset_durability(qos_, DDS_DURABILITY_VOLATILE);
  return *this;
}
Qos& Qos::transient_local() {
  dds_qset_durability(qos_, DDS_DURABILITY_TRANSIENT_LOCAL);
  return *this;
}
Qos& Qos::partition(const std::string& name) {
  dds_qset_partition1(qos_, name.c_str());
  return *this;
}
Qos& Qos::liveliness_automatic(std::chrono::nanoseconds lease) {
  dds_qset_liveliness(qos_, DDS_LIVELINESS_AUTOMATIC, to_dds(lease));
  return *this;
}
Qos& Qos::liveliness_manual_by_topic(std::chrono::nanoseconds lease) {
  dds_qset_liveliness(qos_, DDS_LIVELINESS_MANUAL_BY_TOPIC, to_dds(lease));
  return *this;
}
Qos& Qos::resource_limits(int max_samples, int max_instances, int max_per_instance) {
  dds_qset_resource_limits(qos_, max_samples, max_instances, max_per_instance);
  return *this;
}
Qos& Qos::property(const std::string& name, const std::string& value) {
  dds_qset_prop(qos_, name.c_str(), value.c_str());
  return *this;
}

std::vector<std::string> security_files(const std::string& dir, const std::string& role) {
  return {dir + "/identity_ca.pem",      dir + "/" + role + "_cert.pem",
          dir + "/" + role + "_key.pem", dir + "/permissions_ca.pem",
          dir + "/governance.p7s",       dir + "/permissions_" + role + ".p7s"};
}

std::vector<std::pair<std::string, std::string>> security_properties(const std::string& dir,
                                                                     const std::string& role) {
  const std::vector<std::string> f = security_files(dir, role);
  return {{"dds.sec.auth.library.path", "dds_security_auth"},
          {"dds.sec.auth.library.init", "init_authentication"},
          {"dds.sec.auth.library.finalize", "finalize_authentication"},
          {"dds.sec.crypto.library.path", "dds_security_crypto"},
          {"dds.sec.crypto.library.init", "init_crypto"},
          {"dds.sec.crypto.library.finalize", "finalize_crypto"},
          {"dds.sec.access.library.path", "dds_security_ac"},
          {"dds.sec.access.library.init", "init_access_control"},
          {"dds.sec.access.library.finalize", "finalize_access_control"},
          {"dds.sec.auth.identity_ca", "file:" + f[0]},
          {"dds.sec.auth.identity_certificate", "file:" + f[1]},
          {"dds.sec.auth.private_key", "file:" + f[2]},
          {"dds.sec.access.permissions_ca", "file:" + f[3]},
          {"dds.sec.access.governance", "file:" + f[4]},
          {"dds.sec.access.permissions", "file:" + f[5]}};
}

Qos& Qos::userdata(const std::string& text) {
  dds_qset_userdata(qos_, text.data(), text.size());
  return *this;
}

Status validate_interface(const std::string& interface) {
  if (interface.empty()) return {};
  if (if_nametoindex(interface.c_str()) != 0) return {};
  ifaddrs* list = nullptr;
  if (getifaddrs(&list) == 0) {
    bool found = false;
    char host[NI_MAXHOST];
    for (const ifaddrs* a = list; a && !found; a = a->ifa_next) {
      if (!a->ifa_addr || (a->ifa_addr->sa_family != AF_INET && a->ifa_addr->sa_family != AF_INET6))
        continue;
      const socklen_t size =
          a->ifa_addr->sa_family == AF_INET ? sizeof(sockaddr_in) : sizeof(sockaddr_in6);
      if (getnameinfo(a->ifa_addr, size, host, sizeof host, nullptr, 0, NI_NUMERICHOST) == 0)
        found = interface == host;
    }
    freeifaddrs(list);
    if (found) return {};
  }
  return Status::error(fmt::format(
      "no network interface or local address \"{}\" on this host (`ip -br addr` lists them)",
      interface));
}

Status validate_peer(const std::string& peer) {
  if (peer.empty()) return Status::error("an empty peer (two commas, or a trailing one?)");
  if (peer.size() > 253)
    return Status::error(
        fmt::format("peer \"{}...\" is longer than 253 characters", peer.substr(0, 20)));
  for (char ch : peer)
    if (!std::isalnum(static_cast<unsigned char>(ch)) && ch != '.' && ch != '-' && ch != ':')
      return Status::error(
          fmt::format("peer \"{}\" holds '{}': not an address or host name", peer, ch));
  const bool dotted = std::all_of(peer.begin(), peer.end(), [](char ch) {
    return std::isdigit(static_cast<unsigned char>(ch)) || ch == '.';
  });
  if (dotted) {
    int parts = 0;
    for (std::size_t at = 0; at <= peer.size();) {
      const std::size_t dot = std::min(peer.find('.', at), peer.size());
      const std::string part = peer.substr(at, dot - at);
      if (part.empty() || part.size() > 3 || std::stoi(part) > 255)
        return Status::error(fmt::format("peer \"{}\" is not an IPv4 address", peer));
      ++parts;
      at = dot + 1;
    }
    if (parts != 4) return Status::error(fmt::format("peer \"{}\" is not an IPv4 address", peer));
    return {};
  }
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  addrinfo* found = nullptr;
  const int rc = getaddrinfo(peer.c_str(), nullptr, &hints, &found);
  if (found) freeaddrinfo(found);
  if (rc != 0)
    return Status::error(fmt::format("peer \"{}\" does not resolve: {}", peer, gai_strerror(rc)));
  return {};
}

std::string cyclone_config_xml(const NetworkConfig& net) {
  if (const char* uri = std::getenv("CYCLONEDDS_URI"); uri && *uri) return {};
  std::string peers;
  std::string iface = net.interface;
  if (net.peers.empty() && iface.empty() && !net.multicast) {
    if (!net.loopback_default) return {};
    iface = "lo";
    peers = "<Peer address=\"127.0.0.1\"/>";
  }
  for (const auto& p : net.peers) peers += fmt::format("<Peer address=\"{}\"/>", p);
  // Larger messages and socket buffers for 16-300 KB samples (REFERENCE section 4); the
  // buffer `min` stays default so a low net.core.rmem_max only warns.
  return fmt::format(
      "<CycloneDDS><Domain id=\"any\"><General>{}<AllowMulticast>{}</AllowMulticast>"
      "<MaxMessageSize>65500B</MaxMessageSize></General>"
      "<Discovery><ParticipantIndex>{}</ParticipantIndex>"
      "<MaxAutoParticipantIndex>{}</MaxAutoParticipantIndex><Peers>{}</Peers>{}</Discovery>"
      "<Internal><SocketReceiveBufferSize max=\"8MB\"/><SocketSendBufferSize "
      "max=\"2MB\"/></Internal>"
      "</Domain></CycloneDDS>",
      iface.empty()
          ? ""
          : fmt::format("<Interfaces><NetworkInterface name=\"{}\"/></Interfaces>", iface),
      net.multicast ? "true" : "false",
      // Unicast discovery probes the ports of participant indices 0..max on each peer; with
      // multicast discovery, ephemeral ports and no per-host limit.
      net.multicast && net.peers.empty() ? "none" : "auto", net.max_participant_index, peers,
      net.spdp_interval_s > 0
          ? fmt::format("<SPDPInterval>{}ms</SPDPInterval>",
                        static_cast<long long>(std::lround(net.spdp_interval_s * 1000.0)))
          : std::string());
}

namespace {
// A configured domain exists once per process: the first participant creates it, the last one
// deletes it (deleting a domain deletes every participant in it).
struct DomainRef {
  dds_entity_t entity = 0;
  int users = 0;
};
std::mutex g_domains_mutex;
std::map<std::uint32_t, DomainRef> g_domains;

void acquire_domain(std::uint32_t id, const std::string& xml) {
  std::lock_guard lock(g_domains_mutex);
  DomainRef& d = g_domains[id];
  if (d.users == 0 && !xml.empty())
    d.entity = check(dds_create_domain(id, xml.c_str()), "dds_create_domain");
  ++d.users;
}

void release_domain(std::uint32_t id) {
  std::lock_guard lock(g_domains_mutex);
  DomainRef& d = g_domains[id];
  if (--d.users == 0) {
    if (d.entity > 0) dds_delete(d.entity);
    g_domains.erase(id);
  }
}
}  // namespace

std::string participant_userdata(const std::string& name) {
  char host[256] = {};
  if (gethostname(host, sizeof host - 1) != 0) std::strcpy(host, "unknown");
  std::string process;
  std::getline(std::ifstream("/proc/self/comm"), process);
  return fmt::format("{}\nhost={}\npid={}\nprocess={}", name, host, getpid(), process);
}

Participant::Participant(std::uint32_t domain_id, const NetworkConfig& net,
                         const std::string& process_name)
    : domain_(domain_id) {
  install_cyclone_log_limiter();  // a cut link is a line a window, not a flood
  acquire_domain(domain_id, cyclone_config_xml(net));
  Qos q;
  q.userdata(participant_userdata(process_name));
  if (!net.security_dir.empty())
    for (const auto& [name, value] : security_properties(net.security_dir, net.security_role))
      q.property(name, value);
  pp_ = dds_create_participant(domain_id, q.get(), nullptr);
  if (pp_ < 0) {
    release_domain(domain_id);
    throw DdsError("dds_create_participant", pp_);
  }
}

Participant::~Participant() {
  dds_delete(pp_);  // deletes every child: topics, publishers, writers, readers, waitsets
  release_domain(domain_);
}

TopicBase::TopicBase(Participant& p, const std::string& name, const dds_topic_descriptor_t* desc,
                     const Qos& qos)
    : topic_(check(dds_create_topic(p.handle(), desc, name.c_str(), qos.get(), nullptr),
                   "dds_create_topic")),
      name_(name) {}

WriterBase::WriterBase(Participant& p, TopicBase& t, const Qos& publisher_qos,
                       const Qos& writer_qos)
    : pub_(check(dds_create_publisher(p.handle(), publisher_qos.get(), nullptr),
                 "dds_create_publisher")),
      writer_(check(dds_create_writer(pub_, t.handle(), writer_qos.get(), nullptr),
                    "dds_create_writer")) {}

WriterBase::~WriterBase() {
  // Children of the participant: deleting here only matters when the writer dies first (a
  // deleted participant's children are gone already and this returns an error, ignored).
  if (writer_ > 0) dds_delete(writer_);
  if (pub_ > 0) dds_delete(pub_);
}

Status WriterBase::write_raw(const void* sample) {
  last_rc_ = dds_write(writer_, sample);
  if (last_rc_ == DDS_RETCODE_TIMEOUT)
    return Status::error("dds_write timed out: a reliable reader's history stayed full");
  check(last_rc_, "dds_write");
  return {};
}

Status WriterBase::dispose_raw(const void* sample) {
  last_rc_ = dds_dispose(writer_, sample);
  if (last_rc_ == DDS_RETCODE_TIMEOUT)
    return Status::error("dds_dispose timed out: a reliable reader's history stayed full");
  check(last_rc_, "dds_dispose");
  return {};
}

std::uint32_t WriterBase::matched_readers() const {
  dds_publication_matched_status_t s;
  check(dds_get_publication_matched_status(writer_, &s), "dds_get_publication_matched_status");
  return s.current_count;
}

dds_instance_handle_t WriterBase::instance_handle() const {
  dds_instance_handle_t h = 0;
  check(dds_get_instance_handle(writer_, &h), "dds_get_instance_handle");
  return h;
}

ReaderBase::ReaderBase(Participant& p, TopicBase& t, const Qos& subscriber_qos,
                       const Qos& reader_qos)
    : sub_(check(dds_create_subscriber(p.handle(), subscriber_qos.get(), nullptr),
                 "dds_create_subscriber")),
      reader_(check(dds_create_reader(sub_, t.handle(), reader_qos.get(), nullptr),
                    "dds_create_reader")),
      waitset_(check(dds_create_waitset(p.handle()), "dds_create_waitset")),
      readcond_(
          check(dds_create_readcondition(reader_, DDS_ANY_STATE), "dds_create_readcondition")) {
  check(dds_waitset_attach(waitset_, readcond_, reader_), "dds_waitset_attach");
  check(dds_set_status_mask(reader_, DDS_LIVELINESS_CHANGED_STATUS |
                                         DDS_SUBSCRIPTION_MATCHED_STATUS | DDS_SAMPLE_LOST_STATUS |
                                         DDS_SAMPLE_REJECTED_STATUS | DDS_DATA_AVAILABLE_STATUS),
        "dds_set_status_mask");
}

ReaderBase::~ReaderBase() {
  // Children of the participant: deleting here only matters when the reader dies first.
  dds_waitset_detach(waitset_, readcond_);
  dds_delete(readcond_);
  dds_delete(waitset_);
  dds_delete(reader_);
  dds_delete(sub_);
}

bool ReaderBase::wait(std::chrono::nanoseconds timeout) {
  const dds_return_t n = dds_waitset_wait(waitset_, nullptr, 0, to_dds(timeout));
  check(n, "dds_waitset_wait");
  return n > 0;
}

int ReaderBase::take_raw(int max, const std::function<void(const void*, const SampleMeta&)>& fn) {
  if (static_cast<int>(buffers_.size()) < max) {
    buffers_.assign(max, nullptr);
    infos_.resize(max);
  }
  std::fill(buffers_.begin(), buffers_.begin() + max, nullptr);  // null: Cyclone lends buffers
  const dds_return_t n = dds_take(reader_, buffers_.data(), infos_.data(), max, max);
  check(n, "dds_take");
  int valid = 0;
  for (dds_return_t i = 0; i < n; ++i) {
    SampleMeta m;
    m.valid = infos_[i].valid_data;
    m.source_timestamp_ns = infos_[i].source_timestamp;
    m.writer = infos_[i].publication_handle;
    m.participant = participant_of(m.writer);
    m.instance_alive = infos_[i].instance_state == DDS_IST_ALIVE;
    if (m.valid) ++valid;
    fn(buffers_[i], m);
  }
  if (n > 0) check(dds_return_loan(reader_, buffers_.data(), n), "dds_return_loan");
  return valid;
}

std::uint64_t ReaderBase::participant_of(std::uint64_t writer) {
  if (writer == 0) return 0;
  if (auto it = participants_.find(writer); it != participants_.end()) return it->second;
  dds_builtintopic_endpoint_t* e = dds_get_matched_publication_data(reader_, writer);
  if (!e) return 0;  // no longer matched: not cached, the next sample asks again
  const std::uint64_t p = e->participant_instance_handle;
  dds_builtintopic_free_endpoint(e);
  participants_.emplace(writer, p);
  return p;
}

ReaderStatus ReaderBase::status() {
  ReaderStatus s;
  dds_liveliness_changed_status_t l;
  check(dds_get_liveliness_changed_status(reader_, &l), "dds_get_liveliness_changed_status");
  s.alive_writers = l.alive_count;
  s.not_alive_writers = l.not_alive_count;
  dds_subscription_matched_status_t m;
  check(dds_get_subscription_matched_status(reader_, &m), "dds_get_subscription_matched_status");
  s.matched_writers = m.current_count;
  dds_sample_lost_status_t lost;
  check(dds_get_sample_lost_status(reader_, &lost), "dds_get_sample_lost_status");
  s.lost_samples = lost.total_count;
  dds_sample_rejected_status_t rej;
  check(dds_get_sample_rejected_status(reader_, &rej), "dds_get_sample_rejected_status");
  s.rejected_samples = rej.total_count;
  return s;
}

}  // namespace buckrl::transport
