#include "transport/discovery.hpp"

#include <fmt/format.h>

#include <cstdlib>
#include <thread>

namespace buckrl::transport {

namespace {

std::string guid_text(const dds_guid_t& g) {
  std::string s;
  for (int i = 0; i < 16; ++i) s += fmt::format("{:02x}", g.v[i]);
  return s;
}

std::string prop(const dds_qos_t* q, const char* name) {
  char* v = nullptr;
  if (!q || !dds_qget_prop(q, name, &v) || !v) return {};
  std::string s(v);
  dds_free(v);
  return s;
}

// participant_userdata's text: the name, then key=value lines that fill what Cyclone's
// properties left empty (all of them on a secured participant).
void read_userdata(const std::string& text, ParticipantInfo& pi) {
  std::size_t at = text.find('\n');
  pi.name = text.substr(0, at);
  while (at != std::string::npos) {
    const std::size_t next = text.find('\n', at + 1);
    const std::string line = text.substr(at + 1, next == std::string::npos ? next : next - at - 1);
    const std::size_t eq = line.find('=');
    at = next;
    if (eq == std::string::npos) continue;
    const std::string key = line.substr(0, eq), value = line.substr(eq + 1);
    std::string* field = key == "host"      ? &pi.host
                         : key == "pid"     ? &pi.pid
                         : key == "process" ? &pi.process
                                            : nullptr;
    if (field && field->empty()) *field = value;
  }
}

template <class Fn>
void take_all(dds_entity_t reader, Fn&& fn) {
  void* buf[64];
  dds_sample_info_t info[64];
  for (;;) {
    for (auto& b : buf) b = nullptr;
    const dds_return_t n = dds_take(reader, buf, info, 64, 64);
    check(n, "dds_take (builtin topic)");
    for (dds_return_t i = 0; i < n; ++i)
      if (info[i].valid_data && info[i].instance_state == DDS_IST_ALIVE) fn(buf[i]);
    if (n > 0) check(dds_return_loan(reader, buf, n), "dds_return_loan (builtin topic)");
    if (n < 64) break;
  }
}

/// A reader of one builtin topic, deleted on every path out of discover().
class BuiltinReader {
 public:
  BuiltinReader(Participant& p, dds_entity_t topic, const char* what)
      : h_(check(dds_create_reader(p.handle(), topic, nullptr, nullptr), what)) {}
  ~BuiltinReader() {
    if (const dds_return_t rc = dds_delete(h_); rc < 0)
      fmt::print(stderr, "buckrl: dds_delete (builtin reader): {}\n", dds_strretcode(rc));
  }
  BuiltinReader(const BuiltinReader&) = delete;
  BuiltinReader& operator=(const BuiltinReader&) = delete;
  operator dds_entity_t() const { return h_; }

 private:
  dds_entity_t h_;
};

}  // namespace

Discovery discover(Participant& p, std::chrono::milliseconds settle) {
  const BuiltinReader rp(p, DDS_BUILTIN_TOPIC_DCPSPARTICIPANT,
                         "dds_create_reader (DCPSParticipant)");
  const BuiltinReader rw(p, DDS_BUILTIN_TOPIC_DCPSPUBLICATION,
                         "dds_create_reader (DCPSPublication)");
  const BuiltinReader rr(p, DDS_BUILTIN_TOPIC_DCPSSUBSCRIPTION,
                         "dds_create_reader (DCPSSubscription)");
  std::this_thread::sleep_for(settle);
  Discovery d;
  take_all(rp, [&](void* s) {
    const auto* x = static_cast<const dds_builtintopic_participant_t*>(s);
    ParticipantInfo pi;
    pi.guid = guid_text(x->key);
    pi.host = prop(x->qos, "__Hostname");
    pi.pid = prop(x->qos, "__Pid");
    pi.process = prop(x->qos, "__ProcessName");
    void* ud = nullptr;
    size_t n = 0;
    if (x->qos && dds_qget_userdata(x->qos, &ud, &n) && ud) {
      read_userdata(std::string(static_cast<const char*>(ud), n), pi);
      dds_free(ud);
    }
    d.participants.push_back(pi);
  });
  auto endpoints = [&](dds_entity_t r, bool writer) {
    take_all(r, [&](void* s) {
      const auto* x = static_cast<const dds_builtintopic_endpoint_t*>(s);
      EndpointInfo e;
      e.participant_guid = guid_text(x->participant_key);
      e.topic = x->topic_name ? x->topic_name : "";
      e.type = x->type_name ? x->type_name : "";
      e.is_writer = writer;
      uint32_t n = 0;
      char** ps = nullptr;
      if (x->qos && dds_qget_partition(x->qos, &n, &ps)) {
        for (uint32_t i = 0; i < n; ++i) {
          e.partitions.emplace_back(ps[i]);
          dds_free(ps[i]);
        }
        dds_free(ps);
      }
      d.endpoints.push_back(e);
    });
  };
  endpoints(rw, true);
  endpoints(rr, false);
  return d;
}

}  // namespace buckrl::transport
