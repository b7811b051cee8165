#include "rl/rate_limiter.hpp"

#include <algorithm>
#include <stdexcept>

namespace buckrl::rl {

RateLimiter::RateLimiter(double updates_per_insert, std::uint64_t min_replay,
                         double max_owed_updates)
    : per_insert_(updates_per_insert),
      max_owed_(max_owed_updates),
      min_replay_(std::max<std::uint64_t>(min_replay, 1)) {
  if (!(updates_per_insert > 0.0)) throw std::invalid_argument("updates_per_insert must be > 0");
  if (!(max_owed_updates >= 1.0)) throw std::invalid_argument("max_owed_updates must be >= 1");
}

void RateLimiter::inserted(std::size_t n, std::uint64_t replay_size) {
  if (replay_size < min_replay_) {
    owed_ = 0.0;  // warm-up: these inserts buy nothing
    return;
  }
  owed_ = std::min(owed_ + static_cast<double>(n) * per_insert_, max_owed_);
}

bool RateLimiter::can_update(std::uint64_t replay_size) const {
  return replay_size >= min_replay_ && owed_ >= 1.0;
}

void RateLimiter::updated() { owed_ = std::max(0.0, owed_ - 1.0); }

}  // namespace buckrl::rl
