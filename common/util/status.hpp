#pragma once
/// The one result type of fallible calls at module seams: replay insert, sample and restore,
/// integrator steps, DDS writes and config validators. A Status is ok, or an error whose message
/// names what is wrong (the key, the value, the reason). It is [[nodiscard]], and the build
/// makes a dropped one an error (-Werror=unused-result): a caller handles it or passes it on.
///
/// Exceptions stay for what a caller cannot handle where it stands (a broken invariant, a
/// failed DDS entity, bad input at load time turned into exit 2 by process::run_guarded).

#include <string>
#include <string_view>
#include <utility>

namespace buckrl {

class [[nodiscard]] Status {
 public:
  /// An ok status. Thread-compatible, cheap to copy when ok (no allocation).
  Status() = default;
  /// An error; `message` must be non-empty (an empty one is replaced by "unknown error").
  static Status error(std::string message) {
    Status s;
    s.ok_ = false;
    s.message_ = message.empty() ? std::string("unknown error") : std::move(message);
    return s;
  }

  bool ok() const { return ok_; }
  /// Empty when ok.
  const std::string& message() const { return message_; }
  /// The same status with `prefix` before the message ("replay: " + message); ok stays ok.
  Status prefixed(std::string_view prefix) const {
    return ok_ ? Status() : error(std::string(prefix) + message_);
  }

 private:
  bool ok_ = true;
  std::string message_;
};

}  // namespace buckrl
