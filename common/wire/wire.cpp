#include "wire/wire.hpp"

#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <cstring>

#include "config/run_config.hpp"

namespace buckrl::wire {

void copy_string(char* dst, std::size_t cap, const std::string& s) {
  const std::size_t n = std::min(cap - 1, s.size());
  std::memcpy(dst, s.data(), n);
  dst[n] = '\0';
}

namespace {
template <class Seq, class T>
void point(Seq& seq, std::vector<T>& v) {
  seq._buffer = v.empty() ? nullptr : reinterpret_cast<decltype(seq._buffer)>(v.data());
  seq._length = static_cast<uint32_t>(v.size());
  seq._maximum = static_cast<uint32_t>(v.size());
  seq._release = false;
}
template <class Seq>
bool all_finite(const Seq& s) {
  for (uint32_t i = 0; i < s._length; ++i)
    if (!std::isfinite(s._buffer[i])) return false;
  return true;
}
std::string mdp_mismatch(std::uint64_t got, std::uint64_t want, const char* whose) {
  return fmt::format(
      "MDP fingerprint {:016x} differs from {} {:016x}: the sender's [observation], [actions], "
      "[reward] or timing config is another",
      got, whose, want);
}

}  // namespace

void to_msg(const rl::Architecture& a, std::uint64_t mdp, buckrl_msg_Architecture& m,
            std::vector<int32_t>& hidden) {
  m.mdp = mdp;
  m.kind = static_cast<uint32_t>(a.kind);
  m.obs_dim = a.obs_dim;
  m.num_actions = a.num_actions;
  m.action_dim = a.action_dim;
  hidden.assign(a.hidden.begin(), a.hidden.end());
  point(m.hidden, hidden);
}

rl::Architecture from_msg(const buckrl_msg_Architecture& m) {
  rl::Architecture a;
  a.kind = static_cast<rl::CriticKind>(m.kind);
  a.obs_dim = m.obs_dim;
  a.num_actions = m.num_actions;
  a.action_dim = m.action_dim;
  a.hidden.assign(m.hidden._buffer, m.hidden._buffer + m.hidden._length);
  return a;
}

BatchBuilder::BatchBuilder(int obs_dim, std::size_t capacity) : dim_(obs_dim), capacity_(capacity) {
  obs_.reserve(capacity * obs_dim);
  next_.reserve(capacity * obs_dim);
  for (auto* v : {&reward_, &discount_, &priority_}) v->reserve(capacity);
  action_.reserve(capacity);
  flags_.reserve(capacity);
  plant_index_.reserve(capacity);
  plants_.reserve(capacity);
}

void BatchBuilder::clear() {
  obs_.clear();
  next_.clear();
  reward_.clear();
  discount_.clear();
  priority_.clear();
  action_.clear();
  flags_.clear();
  plant_index_.clear();
  plants_.clear();
}

std::uint16_t BatchBuilder::add_plant(const sim::PlantDraw& d) {
  const double r = d.plant.load_resistance_ohm;
  plants_.push_back({d.plant.vin_v, d.plant.inductance_h, d.plant.capacitance_f,
                     std::isfinite(r) ? r : 0.0, d.p_cpl_w});
  return static_cast<std::uint16_t>(plants_.size() - 1);
}

void BatchBuilder::add(const rl::TransitionView& t, float priority, bool terminated, bool truncated,
                       std::uint16_t plant_slot) {
  obs_.insert(obs_.end(), t.obs.begin(), t.obs.begin() + dim_);
  next_.insert(next_.end(), t.next_obs.begin(), t.next_obs.begin() + dim_);
  action_.push_back(t.action);
  reward_.push_back(t.reward);
  discount_.push_back(t.discount);
  priority_.push_back(priority);
  flags_.push_back(static_cast<std::uint8_t>((terminated ? 1 : 0) | (truncated ? 2 : 0)));
  plant_index_.push_back(plant_slot);
}

void BatchBuilder::view(buckrl_msg_TransitionBatch& m, std::int32_t actor_id,
                        std::uint64_t incarnation, const std::string& run_id, std::uint64_t mdp,
                        std::uint64_t seq, std::uint64_t weights_version) {
  m.actor_id = actor_id;
  m.incarnation = incarnation;
  copy_string(m.run_id, sizeof m.run_id, run_id);
  m.mdp = mdp;
  m.seq = seq;
  m.weights_version = weights_version;
  m.obs_dim = static_cast<uint32_t>(dim_);
  point(m.obs, obs_);
  point(m.next_obs, next_);
  point(m.action, action_);
  point(m.reward, reward_);
  point(m.discount, discount_);
  point(m.flags, flags_);
  point(m.priority, priority_);
  point(m.plant_index, plant_index_);
  point(m.plants, plants_);
}

OwnedBatch copy_batch(const buckrl_msg_TransitionBatch& m) {
  OwnedBatch o;
  o.msg = m;  // the scalars and fixed strings; the sequences are pointed at the copies below
  auto take = [](auto& dst, const auto& seq, auto& field) {
    dst.assign(seq._buffer, seq._buffer + seq._length);
    field._buffer = dst.data();
    field._length = field._maximum = static_cast<uint32_t>(dst.size());
    field._release = false;
  };
  take(o.obs, m.obs, o.msg.obs);
  take(o.next_obs, m.next_obs, o.msg.next_obs);
  take(o.action, m.action, o.msg.action);
  take(o.reward, m.reward, o.msg.reward);
  take(o.discount, m.discount, o.msg.discount);
  take(o.flags, m.flags, o.msg.flags);
  take(o.priority, m.priority, o.msg.priority);
  take(o.plant_index, m.plant_index, o.msg.plant_index);
  take(o.plants, m.plants, o.msg.plants);
  return o;
}

BatchBounds batch_bounds(const config::RunConfig& c) {
  BatchBounds b;
  b.reward_abs = 1.01 * c.dqn.n_step * rl::reward_bound(c.reward, c.vref_v);
  return b;
}

namespace {
template <class Seq>
bool all_within(const Seq& s, double bound) {
  for (uint32_t i = 0; i < s._length; ++i)
    if (!(std::fabs(s._buffer[i]) <= bound)) return false;
  return true;
}
}  // namespace

Status validate_batch(const buckrl_msg_TransitionBatch& m, const std::string& run_id,
                      std::uint64_t mdp, int obs_dim, int num_actions, const BatchBounds& bounds,
                      std::size_t max_count) {
  if (run_id != m.run_id)
    return Status::error(fmt::format("run id \"{}\" is not this run's", m.run_id));
  if (m.mdp != mdp) return Status::error(mdp_mismatch(m.mdp, mdp, "the learner's"));
  if (m.obs_dim != static_cast<uint32_t>(obs_dim))
    return Status::error(
        fmt::format("obs_dim {} differs from the learner's {}", m.obs_dim, obs_dim));
  const std::size_t n = m.action._length;
  if (n == 0) return Status::error("empty batch");
  if (n > max_count)
    return Status::error(fmt::format("{} transitions exceed the limit {}", n, max_count));
  const std::size_t d = obs_dim;
  if (m.obs._length != n * d || m.next_obs._length != n * d || m.reward._length != n ||
      m.discount._length != n || m.flags._length != n || m.priority._length != n ||
      m.plant_index._length != n)
    return Status::error("field lengths disagree with the transition count");
  if (!all_finite(m.obs) || !all_finite(m.next_obs) || !all_finite(m.reward))
    return Status::error("non-finite observation or reward");
  if (!all_within(m.obs, bounds.obs_abs) || !all_within(m.next_obs, bounds.obs_abs))
    return Status::error(fmt::format("an observation beyond +-{:g}", bounds.obs_abs));
  if (!all_within(m.reward, bounds.reward_abs))
    return Status::error(
        fmt::format("a reward beyond +-{:g}, the bound of this run's reward", bounds.reward_abs));
  for (std::size_t i = 0; i < n; ++i) {
    if (m.action._buffer[i] < 0 || m.action._buffer[i] >= num_actions)
      return Status::error(
          fmt::format("action {} out of range [0, {})", m.action._buffer[i], num_actions));
    const float g = m.discount._buffer[i];
    if (!(g >= 0.0f && g <= 1.0f))
      return Status::error(fmt::format("discount {} outside [0, 1]", g));
    const float p = m.priority._buffer[i];
    if (!std::isfinite(p) || p < 0.0f)
      return Status::error(fmt::format("priority {} is NaN, infinite or negative", p));
    if (p > bounds.priority_max)
      return Status::error(fmt::format("priority {:g} beyond {:g}", p, bounds.priority_max));
    if (m.plant_index._buffer[i] >= m.plants._length)
      return Status::error("plant index out of range");
  }
  return {};
}

void WeightsView::view(const rl::Dqn& dqn, const std::string& run_id, std::uint64_t mdp,
                       std::uint64_t epoch, std::uint64_t version, buckrl_msg_Weights& m) {
  copy_string(m.run_id, sizeof m.run_id, run_id);
  m.learner_epoch = epoch;
  m.version = version;
  m.target_version = dqn.target_version();
  m.updates = dqn.updates();
  to_msg(dqn.online().arch(), mdp, m.arch, hidden_);
  auto& on = const_cast<rl::Vector&>(dqn.online().params());
  auto& tg = const_cast<rl::Vector&>(dqn.target().params());
  m.online._buffer = on.data();
  m.online._length = m.online._maximum = static_cast<uint32_t>(on.size());
  m.online._release = false;
  m.target._buffer = tg.data();
  m.target._length = m.target._maximum = static_cast<uint32_t>(tg.size());
  m.target._release = false;
}

Status validate_weights(const buckrl_msg_Weights& m, const std::string& run_id,
                        const rl::Critic& critic, std::uint64_t mdp) {
  const rl::Architecture& arch = critic.arch();
  if (run_id != m.run_id)
    return Status::error(fmt::format("run id \"{}\" is not this run's", m.run_id));
  if (m.arch.mdp != mdp) return Status::error(mdp_mismatch(m.arch.mdp, mdp, "this process's"));
  const rl::Architecture got = from_msg(m.arch);
  if (!(got == arch))
    return Status::error(fmt::format("architecture [{}] differs from this process's [{}]",
                                     got.describe(), arch.describe()));
  if (m.online._length != critic.num_params() || m.target._length != critic.num_params())
    return Status::error(fmt::format("{} online and {} target parameters, the critic has {}",
                                     m.online._length, m.target._length, critic.num_params()));
  if (!all_finite(m.online) || !all_finite(m.target)) return Status::error("non-finite weights");
  return {};
}

std::uint64_t process_start_ns() {
  static const std::uint64_t start =
      static_cast<std::uint64_t>(std::chrono::duration_cast<std::chrono::nanoseconds>(
                                     std::chrono::system_clock::now().time_since_epoch())
                                     .count());
  return start;
}

Status believable_epoch(std::uint64_t epoch_ns, std::uint64_t now_ns) {
  if (epoch_ns == 0) return Status::error("learner epoch 0");
  const double ahead_s = (static_cast<double>(epoch_ns) - static_cast<double>(now_ns)) * 1e-9;
  if (ahead_s > kMaxEpochAheadS)
    return Status::error(fmt::format(
        "learner epoch {} is {:.0f} s ahead of this host's clock (at most {:.0f} s is believed)",
        epoch_ns, ahead_s, kMaxEpochAheadS));
  return {};
}

Status believable_epoch(std::uint64_t epoch_ns) {
  const auto now = std::chrono::system_clock::now().time_since_epoch();
  return believable_epoch(epoch_ns,
                          static_cast<std::uint64_t>(
                              std::chrono::duration_cast<std::chrono::nanoseconds>(now).count()));
}

void load_weights(const buckrl_msg_Weights& m, rl::Critic& online, rl::Critic* target) {
  if (m.online._length != online.num_params())
    throw std::runtime_error(fmt::format("weights hold {} parameters, the critic {}",
                                         m.online._length, online.num_params()));
  online.params() = Eigen::Map<const rl::Vector>(m.online._buffer, m.online._length);
  if (target) target->params() = Eigen::Map<const rl::Vector>(m.target._buffer, m.target._length);
}

}  // namespace buckrl::wire
