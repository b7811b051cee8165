#include "rl/nstep.hpp"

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

NStepTransition NStepAccumulator::front(const float* bootstrap_obs, bool terminal, bool truncated) {
  double r = 0.0, g = 1.0;
  for (int k = 0; k < count_; ++k) {
    r += g * reward_[(head_ + k) % n_];
    g *= gamma_;
  }
  const NStepTransition t{&obs_[static_cast<std::size_t>(head_) * dim_],
                          action_[head_],
                          static_cast<float>(r),
                          terminal ? 0.0f : static_cast<float>(g),
                          bootstrap_obs,
                          terminal,
                          truncated};
  head_ = (head_ + 1) % n_;
  --count_;
  return t;
}

}  // namespace buckrl::rl
