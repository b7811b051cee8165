#pragma once
/// Between the learning core and the DDS messages: building batches and weights samples that
/// view buckrl's own buffers (no copy before serialization), and validating what arrives.
/// Everything that comes off the wire is checked before it touches the replay or a network:
/// sizes, NaN/inf, action range, discount range, priorities, run id and architecture.

#include <cstdint>
#include <string>
#include <vector>

#include "buckrl.h"

namespace buckrl::config {
struct RunConfig;
}
#include "rl/critic.hpp"
#include "rl/dqn.hpp"
#include "rl/replay.hpp"
#include "sim/plant_sampler.hpp"

namespace buckrl::wire {

/// `mdp` is config::mdp_fingerprint of the sender's config.
void to_msg(const rl::Architecture& a, std::uint64_t mdp, buckrl_msg_Architecture& m,
            std::vector<int32_t>& hidden_storage);
rl::Architecture from_msg(const buckrl_msg_Architecture& m);

/// Accumulates an actor's transitions; `view()` fills a TransitionBatch whose sequences point
/// into this builder (valid until the next add/clear). Capacity is reserved up front.
class BatchBuilder {
 public:
  BatchBuilder(int obs_dim, std::size_t capacity);
  std::size_t size() const { return action_.size(); }
  bool full() const { return size() >= capacity_; }
  void clear();
  /// `plant_slot` indexes plants added with add_plant.
  void add(const rl::TransitionView& t, float priority, bool terminated, bool truncated,
           std::uint16_t plant_slot);
  std::uint16_t add_plant(const sim::PlantDraw& d);
  void view(buckrl_msg_TransitionBatch& m, std::int32_t actor_id, std::uint64_t incarnation,
            const std::string& run_id, std::uint64_t mdp, std::uint64_t seq,
            std::uint64_t weights_version);

 private:
  int dim_;
  std::size_t capacity_;
  std::vector<float> obs_, next_, reward_, discount_, priority_;
  std::vector<std::int32_t> action_;
  std::vector<std::uint8_t> flags_;
  std::vector<std::uint16_t> plant_index_;
  std::vector<buckrl_msg_PlantDraw> plants_;
};

/// The largest magnitudes a batch of the run's MDP can hold; finite values beyond them are
/// poison (a forged or broken sample) and refuse the batch.
struct BatchBounds {
  double reward_abs = 1e6;    ///< |n-step reward|
  double obs_abs = 1e6;       ///< |observation feature|
  double priority_max = 1e6;  ///< initial |TD error|
};
/// The bounds of run config `c`: n_step times the largest per-step |reward| its reward
/// section allows (rl::reward_bound), with 1 % to spare; observations and priorities at
/// 1e6 (scaled features are O(1), and |TD| is bounded by 2 |r| / (1 - gamma) once trained).
BatchBounds batch_bounds(const config::RunConfig& c);

/// Ok, or why `m` must be refused. `mdp`, `num_actions`, `obs_dim` are the learner's.
Status validate_batch(const buckrl_msg_TransitionBatch& m, const std::string& run_id,
                      std::uint64_t mdp, int obs_dim, int num_actions,
                      const BatchBounds& bounds = {}, std::size_t max_count = 1 << 16);

/// A batch copied out of DDS's loan, for the learner to hold until its actor has announced
/// itself. `msg` views the vectors below; moving keeps it valid, copying is not allowed.
struct OwnedBatch {
  buckrl_msg_TransitionBatch msg{};
  std::vector<float> obs, next_obs, reward, discount, priority;
  std::vector<std::int32_t> action;
  std::vector<std::uint8_t> flags;
  std::vector<std::uint16_t> plant_index;
  std::vector<buckrl_msg_PlantDraw> plants;
  double received_s = 0.0;   ///< on the holder's clock
  std::uint64_t sender = 0;  ///< who wrote it (transport::SampleMeta::participant)
  OwnedBatch() = default;
  OwnedBatch(OwnedBatch&&) = default;
  OwnedBatch& operator=(OwnedBatch&&) = default;
  OwnedBatch(const OwnedBatch&) = delete;
};
/// A deep copy of `m` (O(transitions)).
OwnedBatch copy_batch(const buckrl_msg_TransitionBatch& m);

/// Offers every transition of a validated batch with its priority to `insert(const
/// rl::TransitionView&, double priority) -> Status` (rl::LearnerCore::insert, or a replay's);
/// returns how many were accepted.
template <class Insert>
std::size_t insert_batch(const buckrl_msg_TransitionBatch& m, Insert&& insert) {
  const std::size_t n = m.action._length, d = m.obs_dim;
  std::size_t accepted = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const rl::TransitionView t{{m.obs._buffer + i * d, d},
                               m.action._buffer[i],
                               m.reward._buffer[i],
                               m.discount._buffer[i],
                               {m.next_obs._buffer + i * d, d}};
    if (insert(t, static_cast<double>(m.priority._buffer[i])).ok()) ++accepted;
  }
  return accepted;
}

/// A Weights sample viewing `dqn`'s parameters.
class WeightsView {
 public:
  /// `epoch`: the learner's (learner_epoch()); `version`: +1 per publication within it.
  void view(const rl::Dqn& dqn, const std::string& run_id, std::uint64_t mdp, std::uint64_t epoch,
            std::uint64_t version, buckrl_msg_Weights& m);

 private:
  std::vector<int32_t> hidden_;
};

/// Why weights `m` cannot be used by `critic` (its architecture and parameter count) on run
/// `run_id` with MDP fingerprint `mdp` (ok when it can). A refused sample changes nothing.
Status validate_weights(const buckrl_msg_Weights& m, const std::string& run_id,
                        const rl::Critic& critic, std::uint64_t mdp);

/// Whether weights of (`epoch`, `version`) replace those held, (`held_epoch`, `held_version`):
/// a newer learner's always (a restarted learner counts versions from 1 again), the same
/// learner's only when newer. Nothing held (epoch 0) takes anything.
inline bool newer_weights(std::uint64_t epoch, std::uint64_t version, std::uint64_t held_epoch,
                          std::uint64_t held_version) {
  return epoch > held_epoch || (epoch == held_epoch && version > held_version);
}

/// The versions the actor acting on (`epoch`, `version`) is behind the newest learner
/// publication it has heard of (`newest_epoch`, `newest_version`, from weights or learner
/// stats): their difference within one learner; every version of a newer learner (it counts
/// from 1) when the actor still acts on an older one's. 0 when it has heard of nothing newer.
inline std::uint64_t staleness(std::uint64_t epoch, std::uint64_t version,
                               std::uint64_t newest_epoch, std::uint64_t newest_version) {
  if (newest_epoch > epoch) return newest_version;
  if (newest_epoch == epoch && newest_version > version) return newest_version - version;
  return 0;
}

/// A process's start time in ns since 1970: the learner's epoch and the actor's incarnation.
/// Larger for a process started later on any host whose clock is synchronized.
std::uint64_t process_start_ns();

/// How far a learner's epoch may lie ahead of this host's clock (s): hosts whose clocks are
/// unsynchronized by minutes still work together; an epoch further ahead is forged, and
/// taking it would make every later real learner look older (its weights ignored for good).
inline constexpr double kMaxEpochAheadS = 600.0;

/// Ok, or why a learner epoch `epoch_ns` cannot be believed at this host's time `now_ns`
/// (both ns since 1970): 0, or more than kMaxEpochAheadS ahead. O(1).
Status believable_epoch(std::uint64_t epoch_ns, std::uint64_t now_ns);
/// The same at this host's present time.
Status believable_epoch(std::uint64_t epoch_ns);

/// An actor index the learner gives an actor that asked for one (the Assignment message).
struct IndexGrant {
  std::int32_t index = 0;
  std::int32_t num_actors = 1;  ///< what its epsilon is spread over: max(expected, index + 1)
};

/// Copies validated weights into `online` (and `target` if non-null).
void load_weights(const buckrl_msg_Weights& m, rl::Critic& online, rl::Critic* target);

void copy_string(char* dst, std::size_t cap, const std::string& s);

}  // namespace buckrl::wire
