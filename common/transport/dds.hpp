#pragma once
/// The one RAII layer over the Cyclone DDS C API. Learning code sees typed writers and readers
/// of idlc-generated structs; no dds_entity_t leaves this header's classes.
///
/// Every DDS return code is checked; failures throw DdsError with dds_strretcode's text and
/// what was being done. QoS objects are spelled out per topic (see topics.hpp) and freed by
/// their owner. Deleting a Participant deletes all its children, so the wrappers below only
/// delete their own entity when destroyed before it. Thread-safety: Cyclone's entities are
/// thread-safe; these wrappers add no state that breaks that, except Reader's loan buffer
/// (one thread per Reader).

#include <dds/dds.h>

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include "util/status.hpp"

namespace buckrl::transport {

class DdsError : public std::runtime_error {
 public:
  DdsError(const std::string& what, dds_return_t rc);
  dds_return_t code() const { return rc_; }

 private:
  dds_return_t rc_;
};

/// Throws DdsError naming `what` when rc < 0; returns rc otherwise.
dds_return_t check(dds_return_t rc, const char* what);

inline dds_duration_t to_dds(std::chrono::nanoseconds d) {
  return static_cast<dds_duration_t>(d.count());
}

/// A QoS under construction; owns its dds_qos_t.
class Qos {
 public:
  Qos();
  ~Qos();
  Qos(const Qos&) = delete;
  Qos& operator=(const Qos&) = delete;
  Qos& reliable(std::chrono::nanoseconds max_blocking);
  Qos& best_effort();
  Qos& keep_last(int depth);
  Qos& keep_all();
  Qos& volatile_durability();
  Qos& transient_local();
  Qos& partition(const std::string& name);
  Qos& liveliness_automatic(std::chrono::nanoseconds lease);
  /// Alive only while each writer writes (or asserts) at least once per `lease`: no
  /// participant-wide liveliness messages (Cyclone sends those to every participant every
  /// 0.8 leases for an automatic lease, N^2 traffic with N actor processes).
  Qos& liveliness_manual_by_topic(std::chrono::nanoseconds lease);
  Qos& resource_limits(int max_samples, int max_instances, int max_samples_per_instance);
  Qos& userdata(const std::string& text);
  Qos& property(const std::string& name, const std::string& value);
  const dds_qos_t* get() const { return qos_; }

 private:
  dds_qos_t* qos_;
};

/// Network settings for a participant. With none set and CYCLONEDDS_URI unset, buckrl runs on
/// loopback with unicast discovery (no multicast needed). With CYCLONEDDS_URI set, that file
/// wins and nothing is generated.
struct NetworkConfig {
  std::vector<std::string> peers;   ///< Unicast discovery peers (host names or addresses).
  std::string interface;            ///< Network interface name or address; empty = loopback.
  int max_participant_index = 120;  ///< Raised from Cyclone's 9: >10 processes per host.
  bool loopback_default = true;     ///< With no peers/interface: lo + peer 127.0.0.1.
  /// Multicast discovery and data (SPDP and user data): no peers needed on a multicast-capable
  /// network, no participant-index limit, and a sample for many readers on one host is sent
  /// once. Without it, unicast to every matched reader.
  bool multicast = false;
  /// Seconds between participant announcements (Cyclone's Discovery/SPDPInterval); 0 keeps
  /// Cyclone's (about 8 s with its 10 s lease). After a link cut longer than the lease the
  /// peers find each other again at the next announcement: 1 s brought ingest back 0.04-0.21 s
  /// after a 10 s cut, against 4.6-5.1 s by default.
  double spdp_interval_s = 0.0;
  /// DDS Security: the keystore `buckrl security init` wrote, and this process's role in it
  /// (learner, actor or monitor). Empty dir = security off.
  std::string security_dir;
  std::string security_role;
};

/// The files of role `role` in keystore `dir`, in the order security_properties uses them:
/// identity CA, certificate, private key, permissions CA, governance, permissions.
std::vector<std::string> security_files(const std::string& dir, const std::string& role);
/// The participant QoS properties (dds.sec.*) that turn on Cyclone's authentication, access
/// control and cryptography plugins with role `role`'s files of keystore `dir`.
std::vector<std::pair<std::string, std::string>> security_properties(const std::string& dir,
                                                                     const std::string& role);

/// Ok, or why `peer` cannot be a discovery peer: it must be an IPv4 address (each part at
/// most 255) or a host name that resolves (getaddrinfo), at most 253 characters of letters,
/// digits, '.', '-' and ':'. Cyclone itself would warn and go on discovering nobody.
Status validate_peer(const std::string& peer);

/// Ok, or why `interface` cannot carry DDS here: a name this host has (if_nametoindex) or an
/// address one of its interfaces holds (getifaddrs). Cyclone would fail later inside
/// dds_create_domain, in every process.
Status validate_interface(const std::string& interface);

/// The highest domain id the keystores of `buckrl security init` govern (its governance's
/// id_range is 0 to this).
inline constexpr int kSecuredDomainMax = 230;

/// The Cyclone XML config that `net` implies (empty when CYCLONEDDS_URI decides).
std::string cyclone_config_xml(const NetworkConfig& net);

/// The USER_DATA every buckrl participant carries: `name`, then "host=", "pid=" and "process="
/// lines. Cyclone's own __Hostname/__Pid properties are not sent once the participant carries
/// DDS Security properties, so `monitor topics` reads these instead. O(1), thread-safe.
std::string participant_userdata(const std::string& name);

class Participant {
 public:
  Participant(std::uint32_t domain_id, const NetworkConfig& net, const std::string& process_name);
  ~Participant();
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;
  dds_entity_t handle() const { return pp_; }  // for the wrappers below; not for learning code
  std::uint32_t domain_id() const { return domain_; }

 private:
  std::uint32_t domain_;
  dds_entity_t pp_ = 0;
};

/// A topic of an idlc-generated type T; `desc` is T's descriptor (T_desc).
class TopicBase {
 public:
  TopicBase(Participant& p, const std::string& name, const dds_topic_descriptor_t* desc,
            const Qos& qos);
  dds_entity_t handle() const { return topic_; }
  const std::string& name() const { return name_; }

 private:
  dds_entity_t topic_;
  std::string name_;
};

/// What came with a sample, in plain types so no DDS type leaves the transport layer.
struct SampleMeta {
  bool valid = false;  ///< carries data (else only a state change)
  std::int64_t source_timestamp_ns = 0;
  std::uint64_t writer = 0;  ///< the writing DataWriter's handle, 0 if unknown
  /// The writer's DomainParticipant (its instance handle), 0 if unknown: the writers of one
  /// process share it, a stranger's process has its own.
  std::uint64_t participant = 0;
  bool instance_alive = true;  ///< false once the instance's writers are all gone
};

/// Counts from the reader's liveliness and matching statuses.
struct ReaderStatus {
  std::uint32_t alive_writers = 0;
  std::uint32_t not_alive_writers = 0;
  std::uint32_t matched_writers = 0;
  std::uint32_t lost_samples = 0;
  std::uint32_t rejected_samples = 0;
};

class WriterBase {
 public:
  WriterBase(Participant& p, TopicBase& t, const Qos& publisher_qos, const Qos& writer_qos);
  /// Deletes the writer (its instances are unregistered: readers see them gone) unless the
  /// participant went first.
  ~WriterBase();
  WriterBase(WriterBase&& o) noexcept : pub_(o.pub_), writer_(o.writer_), last_rc_(o.last_rc_) {
    o.pub_ = o.writer_ = 0;
  }
  WriterBase(const WriterBase&) = delete;
  WriterBase& operator=(const WriterBase&) = delete;
  WriterBase& operator=(WriterBase&&) = delete;
  /// Writes one sample. Blocks at most the writer's max_blocking_time when a reliable
  /// reader's history is full; then returns an error status (the rc kept in last_rc()) and
  /// the sample is not sent. Throws DdsError on any other failure (a deleted entity, a bad
  /// sample). Thread-safe as dds_write is.
  Status write_raw(const void* sample);
  /// Disposes the instance whose key `sample` holds (readers see it not alive); as write_raw.
  Status dispose_raw(const void* sample);
  dds_return_t last_rc() const { return last_rc_; }
  std::uint32_t matched_readers() const;
  dds_instance_handle_t instance_handle() const;

 private:
  dds_entity_t pub_, writer_;
  dds_return_t last_rc_ = 0;
};

template <class T>
class Writer : public WriterBase {
 public:
  using WriterBase::WriterBase;
  Status write(const T& sample) { return write_raw(&sample); }
  Status dispose(const T& sample) { return dispose_raw(&sample); }
};

class ReaderBase {
 public:
  ReaderBase(Participant& p, TopicBase& t, const Qos& subscriber_qos, const Qos& reader_qos);
  ~ReaderBase();
  /// Waits until data is available or `timeout` passes; true if data may be there.
  bool wait(std::chrono::nanoseconds timeout);
  /// Takes up to `max` samples with loans, calls `fn` for each valid one, returns the loan.
  /// Returns the number of valid samples taken.
  int take_raw(int max, const std::function<void(const void*, const SampleMeta&)>& fn);
  ReaderStatus status();

 private:
  /// The participant of matched writer `writer` (cached: it never changes), 0 if unknown.
  std::uint64_t participant_of(std::uint64_t writer);

  dds_entity_t sub_, reader_, waitset_, readcond_;
  std::vector<void*> buffers_;
  std::vector<dds_sample_info_t> infos_;
  std::unordered_map<std::uint64_t, std::uint64_t> participants_;  // writer -> participant
};

template <class T>
class Reader : public ReaderBase {
 public:
  using ReaderBase::ReaderBase;
  int take(int max, const std::function<void(const T&, const SampleMeta&)>& fn) {
    return take_raw(max,
                    [&](const void* p, const SampleMeta& m) { fn(*static_cast<const T*>(p), m); });
  }
};

}  // namespace buckrl::transport
