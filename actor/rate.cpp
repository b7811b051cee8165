#include "actor/rate.hpp"

#include <algorithm>
#include <stdexcept>

namespace buckrl::actor {

ActorThrottle::ActorThrottle(double updates_per_insert, int num_actors, double burst_s)
    : per_insert_(updates_per_insert),
      burst_s_(burst_s),
      num_actors_(num_actors),
      allowed_(kFillStepsPerS / std::max(1, num_actors)) {
  if (!(updates_per_insert > 0.0)) throw std::invalid_argument("updates_per_insert must be > 0");
  if (!(burst_s > 0.0)) throw std::invalid_argument("burst_s must be > 0");
}

void ActorThrottle::on_learner(double updates_per_s, double owed, double max_owed,
                               std::uint32_t actors_alive, std::uint32_t actors_gone) {
  const double unheard = static_cast<double>(num_actors_) - static_cast<double>(actors_gone);
  const double actors = std::max({1.0, static_cast<double>(actors_alive), unheard});
  if (!(updates_per_s > 0.0)) {
    allowed_ = kFillStepsPerS / actors;
    return;
  }
  const double debt = max_owed > 0.0 ? owed / max_owed : 0.0;
  const double share = std::clamp(1.2 - debt, 0.05, 1.2);
  allowed_ = share * updates_per_s / per_insert_ / actors;
}

double ActorThrottle::charge(double now_s, std::size_t steps) {
  const double dt = last_s_ < 0.0 ? 0.0 : std::max(0.0, now_s - last_s_);
  last_s_ = now_s;
  tokens_ = std::min(tokens_ + dt * allowed_, burst_s_ * allowed_);
  tokens_ -= static_cast<double>(steps);
  return tokens_ < 0.0 ? std::min(-tokens_ / allowed_, 0.05) : 0.0;
}

}  // namespace buckrl::actor
