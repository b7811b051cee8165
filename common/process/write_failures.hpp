#pragma once
/// Counts the failed writes of one topic and says the first and every 1000th on stderr, so a
/// lost publication (a weights version, a stats sample) is never silent and never floods the
/// log. Not thread-safe: one per writer, used by the thread that writes.

#include <fmt/format.h>

#include <cstdint>
#include <string>

#include "util/status.hpp"

namespace buckrl::process {

class WriteFailures {
 public:
  /// `program` and `what` name the failure in the log: "buckrl-learner: weights: ...".
  WriteFailures(std::string program, std::string what)
      : program_(std::move(program)), what_(std::move(what)) {}

  /// Records the outcome of one write; returns s.ok(). O(1).
  bool record(const Status& s) {
    if (s.ok()) return true;
    if (count_++ % 1000 == 0)
      fmt::print(stderr, "{}: {} not published ({} so far): {}\n", program_, what_, count_,
                 s.message());
    return false;
  }
  std::uint64_t count() const { return count_; }

 private:
  std::string program_, what_;
  std::uint64_t count_ = 0;
};

}  // namespace buckrl::process
