#pragma once
/// n-step return accumulation per environment lane.
///
/// Feeding (obs, action, reward, next_obs, terminated, truncated) per step, it emits for each
/// step t the transition (s_t, a_t, R = sum_{k<m} gamma^k r_{t+k}, discount, s_{t+m}) with
/// m = n, or fewer at an episode end. discount = gamma^m if the bootstrap state is not terminal,
/// 0 if the episode terminated inside the window; truncation (time limit) bootstraps from the
/// last observation. Contract: O(n) per step, no allocation after construction, not
/// thread-safe.

#include <cstdint>
#include <cstring>
#include <vector>

namespace buckrl::rl {

struct NStepTransition {
  const float* obs;
  std::int32_t action;
  float reward;
  float discount;
  const float* next_obs;
  bool terminated;  ///< the episode terminated inside the window (discount is then 0)
  bool truncated;   ///< the episode was cut by its time limit at the window's end
};

class NStepAccumulator {
 public:
  NStepAccumulator(int n, double gamma, int obs_dim);

  /// Adds one step; calls `emit(const NStepTransition&)` for every transition that is complete
  /// (the pointers are valid during the call only).
  template <class Emit>
  void add(const float* obs, std::int32_t action, float reward, const float* next_obs,
           bool terminated, bool truncated, Emit&& emit) {
    const int slot = (head_ + count_) % n_;
    std::memcpy(&obs_[static_cast<std::size_t>(slot) * dim_], obs, sizeof(float) * dim_);
    action_[slot] = action;
    reward_[slot] = reward;
    ++count_;
    if (terminated || truncated) {
      while (count_ > 0) emit(front(next_obs, terminated, truncated));
      head_ = 0;
      return;
    }
    if (count_ == n_) emit(front(next_obs, false, false));
  }
  /// Drops pending steps (e.g. after an actor restart).
  void clear() { count_ = 0; }

 private:
  /// The oldest pending step's transition, bootstrapping from `bootstrap_obs`; pops it.
  NStepTransition front(const float* bootstrap_obs, bool terminal, bool truncated);

  int n_;
  double gamma_;
  int dim_;
  // Ring of the last n steps.
  std::vector<float> obs_;
  std::vector<std::int32_t> action_;
  std::vector<float> reward_;
  int head_ = 0, count_ = 0;
};

}  // namespace buckrl::rl
