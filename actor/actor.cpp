#include "actor/actor.hpp"

#include <fmt/format.h>
#include <sched.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "actor/rate.hpp"
#include "config/run_config.hpp"
#include "config/toml_reader.hpp"
#include "learner/index_assigner.hpp"
#include "process/write_failures.hpp"
#include "rl/collector.hpp"
#include "rl/converter_env.hpp"
#include "rl/critic.hpp"
#include "security/security.hpp"
#include "transport/topics.hpp"
#include "util/seeds.hpp"
#include "wire/wire.hpp"

namespace buckrl::actor {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;
constexpr std::int32_t kMaxAskedIndex = 1024;  // the learner's ActorTable holds no more

std::string set_priority(const std::string& priority) {
  if (priority == "normal") return {};
  if (priority == "low")
    return ::setpriority(PRIO_PROCESS, 0, 10) == 0
               ? std::string()
               : fmt::format("nice 10: {}", std::strerror(errno));
  if (priority == "idle") {
    sched_param p{};
    return ::sched_setscheduler(0, SCHED_IDLE, &p) == 0
               ? std::string()
               : fmt::format("SCHED_IDLE: {}", std::strerror(errno));
  }
  return fmt::format("unknown priority \"{}\" (idle, low or normal)", priority);
}

double apex_epsilon(double base, int index, int count) {
  if (count <= 1) return base;
  return std::pow(base, 1.0 + 7.0 * index / (count - 1));
}

namespace {

/// One actor process: the experience collector acting with the newest weights, its
/// transitions batched onto the transitions topic at this actor's share of the learner's rate.
/// Each member function is one duty of the loop in run().
class Actor {
 public:
  Actor(const ActorOptions& o, const config::RunConfig& c, double epsilon,
        transport::Participant& pp, transport::Topics& topics)
      : o_(o),
        run_id_(o.service.run_id),
        epsilon_(epsilon),
        actions_(c.actions),
        arch_(config::architecture(c)),
        mdp_(config::mdp_fingerprint(c)),
        // The same initial weights as the learner (same seed): version 0 is meaningful.
        online_(rl::make_critic(arch_, actions_.features(), util::critic_seed(c.seed))),
        target_(online_->clone()),
        seeds_(util::actor_seeds(c.seed, o.actor_index)),
        env_(c.env, c.observation, c.reward, actions_, c.plant, c.randomize, c.vref_v,
             seeds_.env_base, rl::with_seed(c.platform, c.platform.seed + seeds_.env_base)),
        collector_(env_, c.dqn.n_step, c.dqn.gamma, seeds_.exploration),
        pp_(pp),
        topics_(topics),
        w_batch_(transport::make_writer(pp_, topics_.batches, run_id_)),
        w_stats_(transport::make_writer(pp_, topics_.actor_stats, run_id_)),
        r_weights_(transport::make_reader(pp_, topics_.weights, run_id_)),
        r_lstats_(transport::make_reader(pp_, topics_.learner_stats, run_id_)),
        throttle_(c.train.updates_per_insert, o.num_actors),
        builder_(env_.obs_dim(), static_cast<std::size_t>(o.batch_transitions)),
        host_(process::host_name()),
        lane_plant_(env_.num_envs()) {
    new_batch_plants();
  }

  int run() {
    if (!o_.quiet)
      fmt::print(stderr, "buckrl-actor {}/{}: run {} domain {}, {} envs, epsilon {:.4f}, pid {}\n",
                 o_.actor_index, o_.num_actors, run_id_, o_.service.domain, env_.num_envs(),
                 epsilon_, ::getpid());
    if (!wait_for_consumer()) return lost_learner("no learner matched");
    publish_stats(0.0);  // the announcement: the learner takes batches of announced actors only
    auto last_stats = Clock::now();
    std::uint64_t steps_at_stats = 0;
    const auto throttle_epoch = Clock::now();
    while (!process::stop_flag().load() && !run_over_) {
      if (o_.max_env_steps && collector_.env_steps() >= o_.max_env_steps) break;
      poll_weights();
      poll_learner();
      if (learner_silent()) {
        flush();
        return lost_learner("no learner heard from");
      }
      const double sleep_s = throttle_.charge(
          std::chrono::duration<double>(Clock::now() - throttle_epoch).count(), env_.num_envs());
      if (sleep_s > 0.0) std::this_thread::sleep_for(std::chrono::duration<double>(sleep_s));
      collect();
      const auto now = Clock::now();
      const double dt = std::chrono::duration<double>(now - last_stats).count();
      if (dt >= o_.stats_period_s) {
        publish_stats((collector_.env_steps() - steps_at_stats) / dt);
        last_stats = now;
        steps_at_stats = collector_.env_steps();
      }
    }
    flush();
    publish_stats(0.0, true);  // its last word: the learner and monitors see it leave at once
    if (!o_.quiet)
      fmt::print(stderr,
                 "buckrl-actor {}: stopped after {} env steps, {} batches sent, {} dropped at "
                 "send\n",
                 o_.actor_index, collector_.env_steps(), sent_, failures_);
    return learner_failed_ ? 1 : 0;
  }

 private:
  // Volatile transitions written before any reader matched are lost, and the learner counts
  // them as dropped: at full speed that was a fifth of a 3 M-transition run. So produce
  // nothing until a consumer (the learner, or a monitor) is matched; Ctrl-C still stops.
  bool wait_for_consumer() {
    const auto wait_start = Clock::now();
    bool told = false;
    // Both: batches written before their reader matched are lost, and the announcement (the
    // first stats sample) must reach the learner before its batches are refused.
    while ((w_batch_.matched_readers() == 0 || w_stats_.matched_readers() == 0) &&
           !process::stop_flag().load()) {
      if (o_.learner_timeout_s > 0 &&
          Clock::now() - wait_start > std::chrono::duration<double>(o_.learner_timeout_s))
        return false;
      if (!o_.quiet && !told && Clock::now() - wait_start > 2s) {
        fmt::print(stderr, "buckrl-actor {}: waiting for a learner on run {} (domain {})\n",
                   o_.actor_index, run_id_, o_.service.domain);
        told = true;
      }
      std::this_thread::sleep_for(10ms);
    }
    heard_learner_ = Clock::now();
    return true;
  }

  // The learner's stats come twice a second; silence beyond the timeout means it is gone
  // (killed, or its host unreachable) and no new one has come up.
  bool learner_silent() const {
    return o_.learner_timeout_s > 0 &&
           Clock::now() - heard_learner_ > std::chrono::duration<double>(o_.learner_timeout_s);
  }

  int lost_learner(const char* what) {
    fmt::print(stderr, "buckrl-actor {}: {} for {:g} s on run {} (--learner-timeout): exiting\n",
               o_.actor_index, what, o_.learner_timeout_s, run_id_);
    return 3;
  }

  // Backpressure without blocking: once the learner trains, produce no faster than this
  // actor's share of what the learner consumes (actor::ActorThrottle).
  void poll_learner() {
    r_lstats_->take(4, [&](const buckrl_msg_LearnerStats& s, const transport::SampleMeta& m) {
      if (!m.valid || run_id_ != s.run_id) return;
      if (Status why = wire::believable_epoch(s.learner_epoch); !why.ok()) {
        if (rejected_stats_++ == 0)
          fmt::print(stderr, "buckrl-actor {}: refusing learner stats: {}\n", o_.actor_index,
                     why.message());
        return;
      }
      heard_learner_ = Clock::now();
      hear(s.learner_epoch, s.weights_version);
      if (s.failed && !run_over_) {
        run_over_ = learner_failed_ = true;
        fmt::print(stderr, "buckrl-actor {}: the learner stopped on a fatal error: stopping\n",
                   o_.actor_index);
      }
      if (s.finished && !run_over_) {
        run_over_ = true;
        if (!o_.quiet)
          fmt::print(stderr, "buckrl-actor {}: the learner finished the run: stopping\n",
                     o_.actor_index);
      }
      throttle_.on_learner(s.updates_per_s, s.owed_updates, s.max_owed_updates, s.actors_alive,
                           s.actors_gone);
    });
  }

  void poll_weights() {
    r_weights_->take(4, [&](const buckrl_msg_Weights& w, const transport::SampleMeta& m) {
      if (!m.valid) return;
      // A refused sample changes nothing: the actor keeps acting on the last good weights.
      Status why = wire::validate_weights(w, run_id_, *online_, mdp_);
      if (why.ok()) why = wire::believable_epoch(w.learner_epoch);
      if (!why.ok()) {
        if (rejected_weights_++ == 0)
          fmt::print(stderr, "buckrl-actor {}: refusing weights: {}\n", o_.actor_index,
                     why.message());
        return;
      }
      hear(w.learner_epoch, w.version);
      if (!wire::newer_weights(w.learner_epoch, w.version, epoch_, version_)) return;
      if (w.learner_epoch != epoch_ && epoch_ != 0 && !o_.quiet)
        fmt::print(stderr, "buckrl-actor {}: a new learner (epoch {}): taking its weights v{}\n",
                   o_.actor_index, w.learner_epoch, w.version);
      wire::load_weights(w, *online_, target_.get());
      epoch_ = w.learner_epoch;
      version_ = w.version;
    });
  }

  // The newest learner publication heard of, by weights or learner stats.
  void hear(std::uint64_t epoch, std::uint64_t version) {
    if (wire::newer_weights(epoch, version, heard_epoch_, heard_version_))
      heard_epoch_ = epoch, heard_version_ = version;
  }

  // One step of every lane; its transitions, with initial priorities
  // |Q(s,a) - (r + discount max Q_target(s'))| batched over the step, go into the batch.
  void collect() {
    const rl::CollectedStep& got = collector_.step(*online_, epsilon_);
    collector_.initial_priorities(*online_, *target_, priority_);
    for (int k = 0; k < got.size; ++k) {
      builder_.add(got.view(k), priority_[k], got.terminated[k], got.truncated[k],
                   lane_plant_[got.lane[k]]);
      if (builder_.full()) flush();
    }
    for (const auto& e : collector_.ended())
      lane_plant_[e.lane] = builder_.add_plant(env_.plant(e.lane));  // the lane's new episode
  }

  void new_batch_plants() {
    for (int i = 0; i < env_.num_envs(); ++i) lane_plant_[i] = builder_.add_plant(env_.plant(i));
  }

  void flush() {
    if (builder_.size() == 0) return;
    builder_.view(msg_, o_.actor_index, incarnation_, run_id_, mdp_, seq_++, version_);
    // A reliable writer that timed out drops the batch: counted (send_failures), never retried.
    if (w_batch_.write(msg_).ok())
      ++sent_;
    else
      ++failures_;
    builder_.clear();
    new_batch_plants();
  }

  void publish_stats(double sps, bool leaving = false) {
    buckrl_msg_ActorStats s{};
    s.leaving = leaving;
    s.actor_id = o_.actor_index;
    wire::copy_string(s.run_id, sizeof s.run_id, run_id_);
    wire::copy_string(s.host, sizeof s.host, host_);
    s.pid = static_cast<int32_t>(::getpid());
    s.env_steps = collector_.env_steps();
    s.episodes = collector_.episodes();
    s.env_steps_per_s = sps;
    s.mean_return = collector_.mean_return();
    s.epsilon = epsilon_;
    s.weights_version = version_;
    // Against the learner's own count in its stats, so weights lost on the way or a learner
    // whose weights never arrive show here.
    s.staleness =
        static_cast<int64_t>(wire::staleness(epoch_, version_, heard_epoch_, heard_version_));
    s.incarnation = incarnation_;
    s.batches_sent = sent_;
    s.send_failures = failures_;
    stats_failures_.record(w_stats_.write(s));  // the next sample follows in stats_period_s
  }

  const ActorOptions& o_;
  const std::string run_id_;
  const double epsilon_;
  const rl::ActionSpace actions_;
  const rl::Architecture arch_;
  const std::uint64_t mdp_;
  std::unique_ptr<rl::Critic> online_, target_;
  const util::ProcessSeeds seeds_;
  rl::ConverterEnv env_;
  rl::ExperienceCollector collector_;
  transport::Participant& pp_;
  transport::Topics& topics_;
  transport::Writer<buckrl_msg_TransitionBatch> w_batch_;
  transport::Writer<buckrl_msg_ActorStats> w_stats_;
  std::unique_ptr<transport::Reader<buckrl_msg_Weights>> r_weights_;
  std::unique_ptr<transport::Reader<buckrl_msg_LearnerStats>> r_lstats_;
  actor::ActorThrottle throttle_;
  wire::BatchBuilder builder_;
  const std::string host_;
  buckrl_msg_TransitionBatch msg_{};
  Clock::time_point heard_learner_ = Clock::now();
  const std::uint64_t incarnation_ = wire::process_start_ns();
  std::uint64_t seq_ = 0, epoch_ = 0, version_ = 0, heard_epoch_ = 0, heard_version_ = 0;
  std::uint64_t sent_ = 0, failures_ = 0, rejected_weights_ = 0, rejected_stats_ = 0;
  process::WriteFailures stats_failures_{"buckrl-actor", "actor stats"};
  bool run_over_ = false;        // the learner said the run reached its budget (or failed)
  bool learner_failed_ = false;  // it said it stopped on a fatal error
  std::vector<float> priority_;
  std::vector<std::uint16_t> lane_plant_;
};

// An actor started with --actor-index auto asks the learner on the join topic and waits for
// its answer, at most --learner-timeout. The join sample is transient-local: a learner that
// starts later still reads it.
std::optional<wire::IndexGrant> ask_for_index(const ActorOptions& o, transport::Participant& pp,
                                              transport::Topics& topics) {
  const std::string& run_id = o.service.run_id;
  auto w = transport::make_writer(pp, topics.joins, run_id);
  auto r = transport::make_reader(pp, topics.assignments, run_id);
  buckrl_msg_Join j{};
  j.incarnation = wire::process_start_ns();
  wire::copy_string(j.run_id, sizeof j.run_id, run_id);
  wire::copy_string(j.host, sizeof j.host, process::host_name());
  j.pid = static_cast<int32_t>(::getpid());
  // Unsent, the join is not heard: the wait below then ends at --learner-timeout, saying so.
  process::WriteFailures("buckrl-actor", "join").record(w.write(j));
  const auto start = Clock::now();
  bool told = false;
  std::optional<wire::IndexGrant> got;
  while (!got && !process::stop_flag().load()) {
    if (o.learner_timeout_s > 0 &&
        Clock::now() - start > std::chrono::duration<double>(o.learner_timeout_s)) {
      fmt::print(stderr,
                 "buckrl-actor: no learner gave an index for {:g} s on run {} "
                 "(--learner-timeout): exiting\n",
                 o.learner_timeout_s, run_id);
      return std::nullopt;
    }
    if (!o.quiet && !told && Clock::now() - start > 2s) {
      fmt::print(stderr, "buckrl-actor: waiting for a learner to give an index on run {}\n",
                 run_id);
      told = true;
    }
    r->wait(100ms);
    r->take(16, [&](const buckrl_msg_Assignment& a, const transport::SampleMeta& m) {
      if (!m.valid || a.incarnation != j.incarnation || run_id != a.run_id) return;
      if (a.actor_index < 0 || a.actor_index >= kMaxAskedIndex || a.num_actors <= a.actor_index ||
          a.num_actors > kMaxAskedIndex) {
        fmt::print(stderr, "buckrl-actor: refusing assignment of index {} of {}\n", a.actor_index,
                   a.num_actors);
        return;
      }
      got = wire::IndexGrant{a.actor_index, a.num_actors};
    });
  }
  return got;
}

}  // namespace

int run_actor(const ActorOptions& given) {
  ActorOptions o = given;
  config::RunConfig c = config::load_run_config(o.service.config, o.service.sets);
  if (o.num_envs) c.env.num_envs = *o.num_envs;
  if (Status e = transport::validate_run_id(o.service.run_id); !e.ok())
    throw config::ConfigError("--run-id: " + e.message());
  security::require_keystore(o.service.net);
  if (!o.ask_index && (o.actor_index < 0 || o.actor_index >= o.num_actors))
    throw config::ConfigError(fmt::format("--actor-index {} must be in [0, --num-actors {})",
                                          o.actor_index, o.num_actors));
  // Before the participant, so Cyclone's threads inherit it.
  if (auto why = set_priority(o.priority); !why.empty())
    fmt::print(stderr, "buckrl-actor: keeps its priority: {}\n", why);
  transport::Participant pp(
      o.service.domain, o.service.net,
      o.ask_index ? std::string("buckrl-actor") : fmt::format("buckrl-actor-{}", o.actor_index));
  transport::Topics topics(pp);
  if (o.ask_index) {
    const auto g = ask_for_index(o, pp, topics);
    if (!g) return process::stop_flag().load() ? 0 : 3;
    o.actor_index = g->index;
    o.num_actors = g->num_actors;
  }
  const double epsilon =
      o.epsilon.value_or(apex_epsilon(o.epsilon_base, o.actor_index, o.num_actors));
  if (!(epsilon >= 0.0 && epsilon <= 1.0)) throw config::ConfigError("--epsilon must be in [0, 1]");
  Actor actor(o, c, epsilon, pp, topics);
  return actor.run();
}

}  // namespace buckrl::actor
