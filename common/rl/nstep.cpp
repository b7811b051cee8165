#include "rl/nstep.hpp"

#include <algorithm>
#include <cstring>
#include <stdexcept>

namespace buckrl::rl {

NStepAccumulator::NStepAccumulator(int n, double gamma, int obs_dim)
    : n_(n),
      gamma_(gamma),
      dim_(obs_dim),
      obs_(static_cast<std::size_t>(n) * obs_dim),
      action_(n),
      reward_(n) {
  if (n < 1) throw std::invalid_argument("n-step: n must be >= 1");
  if (!(gamma >= 0.0 && gamma <= 1.0))
    throw std::invalid_argument("n-step: gamma must be in [0, 1]");
}

void NStepAccumulator::emit_front(const float* bootstrap_obs, bool terminal,
                                  const std::function<void(const NStepTransition&)>& emit) {
  double r = 0.0, g = 1.0;
  for (int k = 0; k < count_; ++k) {
    r += g * reward_[(head_ + k) % n_];
    g *= gamma_;
  }
  emit({&obs_[static_cast<std::size_t>(head_) * dim_], action_[head_], static_cast<float>(r),
        terminal ? 0.0f : static_cast<float>(g), bootstrap_obs});
  head_ = (head_ + 1) % n_;
  --count_;
}

void NStepAccumulator::add(const float* obs, std::int32_t action, float reward,
                           const float* next_obs, bool terminated, bool truncated,
                           const std::function<void(const NStepTransition&)>& emit) {
  const int slot = (head_ + count_) % n_;
  std::memcpy(&obs_[static_cast<std::size_t>(slot) * dim_], obs, sizeof(float) * dim_);
  action_[slot] = action;
  reward_[slot] = reward;
  ++count_;
  if (terminated || truncated) {
    while (count_ > 0) emit_front(next_obs, terminated, emit);
    head_ = 0;
    return;
  }
  if (count_ == n_) emit_front(next_obs, false, emit);
}

}  // namespace buckrl::rl
