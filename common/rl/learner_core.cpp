#include "rl/learner_core.hpp"

#include <utility>

namespace buckrl::rl {

LearnerCore::LearnerCore(const LearnerCoreConfig& c, std::unique_ptr<Critic> online)
    : c_(c),
      dqn_(c.dqn, std::move(online)),
      replay_(c.replay, dqn_.online().arch().obs_dim, c.replay_seed),
      limiter_(c.updates_per_insert, c.min_replay, c.max_owed_updates) {}

Status LearnerCore::insert(const TransitionView& t, std::optional<double> priority) {
  Status s = replay_.insert(t, priority);
  if (s.ok()) ++unpaid_;
  return s;
}

Status LearnerCore::update_once() {
  limiter_.updated();
  if (Status s = replay_.sample(c_.batch_size, replay_.beta(dqn_.updates()), batch_); !s.ok())
    return Status::error("replay sample: " + s.message());
  const UpdateStats u = dqn_.update(batch_, td_);
  if (Status s = replay_.update_priorities(batch_.index,
                                           {td_.data(), static_cast<std::size_t>(td_.size())});
      !s.ok())
    return Status::error("priority update: " + s.message());
  ++sums_.updates;
  sums_.loss += u.loss;
  sums_.mean_q += u.mean_q;
  sums_.grad_norm += u.grad_norm;
  return {};
}

UpdateMeans LearnerCore::take_means() {
  UpdateMeans m = sums_;
  if (m.updates > 0) {
    m.loss /= m.updates;
    m.mean_q /= m.updates;
    m.grad_norm /= m.updates;
  }
  sums_ = {};
  return m;
}

}  // namespace buckrl::rl
