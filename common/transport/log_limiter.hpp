#pragma once
/// Cyclone DDS's own log lines, rate-limited: a cut link made Cyclone print about 450 lines/s of
/// `ddsi_udp_conn_write ... failed` into an actor's log for as long as the cut lasted. Each
/// source line of Cyclone (file:line) is said the first time, then at most once per `window_s`
/// with the count of the lines it stood for.
///
/// Contract: LogLimiter is thread-safe (Cyclone logs from its own threads); admit() is O(log
/// sources) and allocates only for a new source. install_cyclone_log_limiter() routes Cyclone's
/// log sink (dds_set_log_sink) through one process-wide limiter writing to stderr; idempotent.

#include <cstdint>
#include <map>
#include <mutex>
#include <optional>
#include <string>

namespace buckrl::transport {

class LogLimiter {
 public:
  explicit LogLimiter(double window_s = 10.0) : window_s_(window_s) {}
  /// The line to write for message `text` from source `source` at time `now_s`, or nothing
  /// when it is suppressed: the first of a source as is, later ones once per window prefixed
  /// with how many were suppressed since the last one written.
  std::optional<std::string> admit(const std::string& source, const std::string& text,
                                   double now_s);

 private:
  struct Source {
    double said_s = 0.0;
    std::uint64_t suppressed = 0;
  };
  double window_s_;
  std::mutex mutex_;
  std::map<std::string, Source> sources_;
};

void install_cyclone_log_limiter();

}  // namespace buckrl::transport
