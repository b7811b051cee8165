#include "rl/replay.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <sstream>

namespace buckrl::rl {

Status validate(const ReplayConfig& c) {
  if (c.capacity == 0) return Status::error("capacity must be > 0");
  if (!(c.alpha >= 0.0 && c.alpha <= 1.0))
    return Status::error(fmt::format("alpha must be in [0, 1] (got {})", c.alpha));
  if (!(c.beta0 >= 0.0 && c.beta0 <= 1.0))
    return Status::error(fmt::format("beta0 must be in [0, 1] (got {})", c.beta0));
  if (!(c.priority_eps > 0.0) || !std::isfinite(c.priority_eps))
    return Status::error("priority_eps must be > 0");
  return {};
}

void Batch::resize(std::size_t n, int dim) {
  size = n;
  obs_dim = dim;
  obs.resize(n * dim);
  next_obs.resize(n * dim);
  action.resize(n);
  reward.resize(n);
  discount.resize(n);
  weight.resize(n);
  index.resize(n);
}

PrioritizedReplay::PrioritizedReplay(const ReplayConfig& config, int obs_dim, std::uint64_t seed)
    : config_(config),
      obs_dim_(obs_dim),
      stride_((2 * static_cast<std::size_t>(std::max(obs_dim, 0)) + 3 + 15) / 16 * 16),

      priority_(config.capacity, 0.0),
      tree_(config.capacity),
      rng_(seed) {
  if (Status e = validate(config); !e.ok()) throw std::invalid_argument("replay: " + e.message());
  if (obs_dim <= 0) throw std::invalid_argument("replay: obs_dim must be > 0");
  block_ = allocate_zeroed_huge(config.capacity * stride_ * sizeof(float));
}

double PrioritizedReplay::scaled(double p) const {
  if (!config_.prioritized) return 1.0;
  return config_.alpha == 1.0 ? p : std::pow(p, config_.alpha);
}

double PrioritizedReplay::leaf_priority(std::size_t slot) const { return priority_[slot]; }

Status PrioritizedReplay::insert(const TransitionView& t, std::optional<double> priority) {
  if (t.obs.size() != static_cast<std::size_t>(obs_dim_) ||
      t.next_obs.size() != static_cast<std::size_t>(obs_dim_))
    return Status::error(
        fmt::format("observation size {} / {} != {}", t.obs.size(), t.next_obs.size(), obs_dim_));
  for (int i = 0; i < obs_dim_; ++i)
    if (!std::isfinite(t.obs[i]) || !std::isfinite(t.next_obs[i]))
      return Status::error("non-finite observation");
  if (!std::isfinite(t.reward) || !std::isfinite(t.discount) || t.discount < 0.0f ||
      t.discount > 1.0f)
    return Status::error("non-finite reward or discount outside [0, 1]");
  if (priority && (!std::isfinite(*priority) || *priority < 0.0))
    return Status::error(fmt::format("priority {} is NaN, infinite or negative", *priority));
  if (t.action < 0) return Status::error("negative action index");
  const double p = priority ? *priority + config_.priority_eps : max_priority_;
  const std::size_t slot = next_;
  float* r = row_ptr(slot);
  std::memcpy(r, t.obs.data(), sizeof(float) * obs_dim_);
  std::memcpy(r + obs_dim_, t.next_obs.data(), sizeof(float) * obs_dim_);
  r[2 * obs_dim_] = t.reward;
  r[2 * obs_dim_ + 1] = t.discount;
  std::memcpy(r + 2 * obs_dim_ + 2, &t.action, sizeof(std::int32_t));
  priority_[slot] = p;
  tree_.set(slot, scaled(p));
  max_priority_ = std::max(max_priority_, p);
  next_ = (next_ + 1) % config_.capacity;
  size_ = std::min(size_ + 1, config_.capacity);
  ++inserted_;
  return {};
}

Status PrioritizedReplay::sample(std::size_t n, double beta, Batch& out) {
  if (size_ == 0) return Status::error("sample from an empty replay");
  if (!std::isfinite(beta) || beta < 0.0) return Status::error("beta must be >= 0");
  if (out.size != n || out.obs_dim != obs_dim_) out.resize(n, obs_dim_);
  if (slot_.size() < n) {  // grows once per new batch size, never in steady state
    mass_.resize(n);
    node_.resize(n);
    slot_.resize(n);
  }
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const double total = tree_.total();
  if (config_.prioritized) {
    // Stratified: one draw in each of n equal slices of the priority mass.
    const double segment = total / static_cast<double>(n);
    const double top = std::nextafter(total, 0.0);
    // 53 random bits straight to [0, 1): uniform_real_distribution's generate_canonical is
    // slower than the draw itself.
    for (std::size_t b = 0; b < n; ++b)
      mass_[b] = std::min((b + static_cast<double>(rng_() >> 11) * 0x1.0p-53) * segment, top);
    tree_.find_batch(mass_.data(), n, node_.data(), slot_.data());
  } else {
    std::uniform_int_distribution<std::size_t> pick(0, size_ - 1);
    for (std::size_t b = 0; b < n; ++b) slot_[b] = pick(rng_);
  }
  for (std::size_t b = 0; b < n; ++b) __builtin_prefetch(row_ptr(slot_[b]));
  double max_w = 0.0;
  const double inv_total = 1.0 / total;
  for (std::size_t b = 0; b < n; ++b) {
    const std::size_t slot = slot_[b];
    double w = 1.0;
    if (config_.prioritized)
      w = std::pow(static_cast<float>(static_cast<double>(size_) * tree_.get(slot) * inv_total),
                   static_cast<float>(-beta));  // float pow: half the cost of double
    max_w = std::max(max_w, w);
    out.index[b] = slot;
    out.weight[b] = static_cast<float>(w);
    const float* r = row_ptr(slot);
    std::memcpy(&out.obs[b * obs_dim_], r, sizeof(float) * obs_dim_);
    std::memcpy(&out.next_obs[b * obs_dim_], r + obs_dim_, sizeof(float) * obs_dim_);
    out.reward[b] = r[2 * obs_dim_];
    out.discount[b] = r[2 * obs_dim_ + 1];
    std::memcpy(&out.action[b], r + 2 * obs_dim_ + 2, sizeof(std::int32_t));
  }
  for (std::size_t b = 0; b < n; ++b) out.weight[b] = static_cast<float>(out.weight[b] / max_w);
  return {};
}

Status PrioritizedReplay::update_priorities(std::span<const std::uint64_t> index,
                                            std::span<const float> td_abs) {
  if (index.size() != td_abs.size()) return Status::error("index and priority counts differ");
  for (std::size_t i = 0; i < index.size(); ++i) {
    if (index[i] >= size_)
      return Status::error(fmt::format("slot {} is not in the replay", index[i]));
    if (!std::isfinite(td_abs[i]) || td_abs[i] < 0.0f)
      return Status::error(
          fmt::format("priority {} for slot {} is NaN, infinite or negative", td_abs[i], index[i]));
  }
  for (std::size_t i = 0; i < index.size(); ++i) {
    const double p = static_cast<double>(td_abs[i]) + config_.priority_eps;
    priority_[index[i]] = p;
    tree_.set(index[i], scaled(p));
    max_priority_ = std::max(max_priority_, p);
  }
  return {};
}

double PrioritizedReplay::beta(std::uint64_t update) const {
  if (config_.beta_steps == 0) return 1.0;
  const double f =
      std::min(1.0, static_cast<double>(update) / static_cast<double>(config_.beta_steps));
  return config_.beta0 + f * (1.0 - config_.beta0);
}

double PrioritizedReplay::check_and_rebuild() {
  const double exact = tree_.leaf_sum();
  const double drift = std::abs(tree_.total() - exact);
  if (drift > 1e-9 * std::max(1.0, exact)) tree_.rebuild();
  return drift;
}

Status PrioritizedReplay::restore(std::size_t size, std::size_t next, std::uint64_t inserted,
                                  double max_priority, std::span<const float> obs,
                                  std::span<const float> next_obs,
                                  std::span<const std::int32_t> action,
                                  std::span<const float> reward, std::span<const float> discount,
                                  std::span<const double> priority, const std::string& rng_state) {
  const std::size_t d = obs_dim_;
  if (size > config_.capacity || next >= config_.capacity || obs.size() != size * d ||
      next_obs.size() != size * d || action.size() != size || reward.size() != size ||
      discount.size() != size || priority.size() != size)
    return Status::error("replay restore: sizes do not match this replay's capacity and shape");
  for (double p : priority)
    if (!std::isfinite(p) || p < 0.0) return Status::error("replay restore: bad priority");
  std::mt19937_64 rng;
  std::istringstream is(rng_state);
  is >> rng;
  if (!is) return Status::error("replay restore: bad random state");
  for (std::size_t i = 0; i < size; ++i) {
    float* r = row_ptr(i);
    std::memcpy(r, &obs[i * d], sizeof(float) * d);
    std::memcpy(r + d, &next_obs[i * d], sizeof(float) * d);
    r[2 * d] = reward[i];
    r[2 * d + 1] = discount[i];
    std::memcpy(r + 2 * d + 2, &action[i], sizeof(std::int32_t));
  }
  for (std::size_t i = 0; i < config_.capacity; ++i) {
    priority_[i] = i < size ? priority[i] : 0.0;
    tree_.set(i, i < size ? scaled(priority[i]) : 0.0);
  }
  size_ = size;
  next_ = next;
  inserted_ = inserted;
  max_priority_ = max_priority;
  rng_ = rng;
  return {};
}

TransitionView PrioritizedReplay::row(std::size_t slot) const {
  const float* r = row_ptr(slot);
  TransitionView v;
  v.obs = {r, static_cast<std::size_t>(obs_dim_)};
  v.next_obs = {r + obs_dim_, static_cast<std::size_t>(obs_dim_)};
  v.reward = r[2 * obs_dim_];
  v.discount = r[2 * obs_dim_ + 1];
  std::memcpy(&v.action, r + 2 * obs_dim_ + 2, sizeof(std::int32_t));
  return v;
}

std::string PrioritizedReplay::rng_state() const {
  std::ostringstream os;
  os << rng_;
  return os.str();
}

}  // namespace buckrl::rl
