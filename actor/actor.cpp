#include "actor/actor.hpp"

#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <thread>

#include "config/run_config.hpp"
#include "config/toml_reader.hpp"
#include "rl/collector.hpp"
#include "rl/converter_env.hpp"
#include "rl/critic.hpp"
#include "service/rate.hpp"
#include "service/wire.hpp"
#include "transport/topics.hpp"

namespace buckrl::actor {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

double apex_epsilon(double base, int index, int count) {
  if (count <= 1) return base;
  return std::pow(base, 1.0 + 7.0 * index / (count - 1));
}

int run_actor(const ActorOptions& o) {
  config::RunConfig c = config::load_run_config(o.service.config, o.service.sets);
  if (o.num_envs) c.env.num_envs = *o.num_envs;
  if (auto e = transport::validate_run_id(o.service.run_id); !e.empty())
    throw config::ConfigError("--run-id: " + e);
  if (o.actor_index < 0 || o.actor_index >= o.num_actors)
    throw config::ConfigError(fmt::format("--actor-index {} must be in [0, --num-actors {})",
                                          o.actor_index, o.num_actors));
  const double epsilon =
      o.epsilon.value_or(apex_epsilon(o.epsilon_base, o.actor_index, o.num_actors));
  if (!(epsilon >= 0.0 && epsilon <= 1.0)) throw config::ConfigError("--epsilon must be in [0, 1]");

  const rl::ActionSpace actions(c.actions);
  const rl::Architecture arch = config::architecture(c);
  const std::uint64_t mdp = config::mdp_fingerprint(c);
  // The same initial weights as the learner (same seed): version 0 is meaningful.
  auto online = rl::make_critic(arch, actions.features(), c.seed);
  auto target = online->clone();
  const std::uint64_t seed = c.seed + 1'000'003ULL * static_cast<std::uint64_t>(o.actor_index + 1);
  rl::ConverterEnv env(c.env, c.observation, c.reward, actions, c.plant, c.randomize, c.vref_v,
                       seed);
  const int n_env = env.num_envs(), dim = env.obs_dim();
  rl::ExperienceCollector collector(env, c.dqn.n_step, c.dqn.gamma, seed ^ 0x5bd1e995ULL);

  transport::Participant pp(o.service.domain, o.service.net,
                            fmt::format("buckrl-actor-{}", o.actor_index));
  transport::Topic<buckrl_msg_TransitionBatch> t_batch(pp);
  transport::Topic<buckrl_msg_Weights> t_weights(pp);
  transport::Topic<buckrl_msg_ActorStats> t_stats(pp);
  auto w_batch = transport::make_writer(pp, t_batch, o.service.run_id);
  auto w_stats = transport::make_writer(pp, t_stats, o.service.run_id);
  auto r_weights = transport::make_reader(pp, t_weights, o.service.run_id);
  transport::Topic<buckrl_msg_LearnerStats> t_lstats(pp);
  auto r_lstats = transport::make_reader(pp, t_lstats, o.service.run_id);
  // Backpressure without blocking: once the learner trains, produce no faster than this
  // actor's share of what the learner consumes (service::ActorThrottle).
  service::ActorThrottle throttle(c.train.updates_per_insert, o.num_actors);
  auto poll_learner = [&] {
    r_lstats->take(4, [&](const buckrl_msg_LearnerStats& s, const transport::SampleMeta& m) {
      if (!m.valid || o.service.run_id != s.run_id) return;
      throttle.on_learner(s.updates_per_s, s.owed_updates, s.max_owed_updates, s.actors_alive);
    });
  };

  service::BatchBuilder builder(dim, static_cast<std::size_t>(o.batch_transitions));
  buckrl_msg_TransitionBatch msg{};
  std::uint64_t seq = 0, version = 0, learner_version = 0;
  std::uint64_t sent = 0, failures = 0, rejected_weights = 0;
  const std::string host = service::host_name();

  std::vector<float> priority;
  std::vector<std::uint16_t> lane_plant(n_env);
  for (int i = 0; i < n_env; ++i) lane_plant[i] = builder.add_plant(env.plant(i));

  auto poll_weights = [&] {
    r_weights->take(4, [&](const buckrl_msg_Weights& w, const transport::SampleMeta& m) {
      if (!m.valid) return;
      const std::string why = service::validate_weights(w, o.service.run_id, arch, mdp);
      if (!why.empty()) {
        if (rejected_weights++ == 0)
          fmt::print(stderr, "buckrl-actor {}: refusing weights: {}\n", o.actor_index, why);
        return;
      }
      learner_version = std::max(learner_version, w.version);
      if (w.version < version && version != 0) return;
      service::load_weights(w, *online, target.get());
      version = w.version;
    });
  };
  auto publish_stats = [&](double sps) {
    buckrl_msg_ActorStats s{};
    s.actor_id = o.actor_index;
    service::copy_string(s.run_id, sizeof s.run_id, o.service.run_id);
    service::copy_string(s.host, sizeof s.host, host);
    s.pid = static_cast<int32_t>(::getpid());
    s.env_steps = collector.env_steps();
    s.episodes = collector.episodes();
    s.env_steps_per_s = sps;
    s.mean_return = collector.mean_return();
    s.epsilon = epsilon;
    s.weights_version = version;
    s.staleness = static_cast<int64_t>(learner_version) - static_cast<int64_t>(version);
    s.batches_sent = sent;
    s.send_failures = failures;
    w_stats.write(s);
  };
  auto flush = [&] {
    if (builder.size() == 0) return;
    builder.view(msg, o.actor_index, o.service.run_id, mdp, seq++, version);
    if (w_batch.write(msg))
      ++sent;
    else
      ++failures;  // reliable writer timed out: the batch is dropped, counted, never retried
    builder.clear();
    for (int i = 0; i < n_env; ++i) lane_plant[i] = builder.add_plant(env.plant(i));
  };

  if (!o.quiet)
    fmt::print(stderr, "buckrl-actor {}/{}: run {} domain {}, {} envs, epsilon {:.4f}, pid {}\n",
               o.actor_index, o.num_actors, o.service.run_id, o.service.domain, n_env, epsilon,
               ::getpid());
  // Volatile transitions written before any reader matched are lost, and the learner counts
  // them as dropped: at full speed that was a fifth of a 3 M-transition run. So produce
  // nothing until a consumer (the learner, or a monitor) is matched; Ctrl-C still stops.
  const auto wait_start = Clock::now();
  bool told = false;
  while (w_batch.matched_readers() == 0 && !service::stop_flag().load()) {
    if (!o.quiet && !told && Clock::now() - wait_start > 2s) {
      fmt::print(stderr, "buckrl-actor {}: waiting for a learner on run {} (domain {})\n",
                 o.actor_index, o.service.run_id, o.service.domain);
      told = true;
    }
    std::this_thread::sleep_for(10ms);
  }
  auto last_stats = Clock::now();
  std::uint64_t steps_at_stats = 0;
  const auto throttle_epoch = Clock::now();
  while (!service::stop_flag().load()) {
    if (o.max_env_steps && collector.env_steps() >= o.max_env_steps) break;
    poll_weights();
    poll_learner();
    const double sleep_s = throttle.charge(
        std::chrono::duration<double>(Clock::now() - throttle_epoch).count(), n_env);
    if (sleep_s > 0.0) std::this_thread::sleep_for(std::chrono::duration<double>(sleep_s));
    const rl::CollectedStep& got = collector.step(*online, epsilon);
    // Initial priorities |Q(s,a) - (r + discount max Q_target(s'))|, batched over the step.
    collector.initial_priorities(*online, *target, priority);
    for (int k = 0; k < got.size; ++k) {
      builder.add(got.view(k), priority[k], got.terminated[k], got.truncated[k],
                  lane_plant[got.lane[k]]);
      if (builder.full()) flush();
    }
    for (const auto& e : collector.ended())
      lane_plant[e.lane] = builder.add_plant(env.plant(e.lane));  // the lane's new episode
    const auto now = Clock::now();
    const double dt = std::chrono::duration<double>(now - last_stats).count();
    if (dt >= o.stats_period_s) {
      publish_stats((collector.env_steps() - steps_at_stats) / dt);
      last_stats = now;
      steps_at_stats = collector.env_steps();
    }
  }
  flush();
  publish_stats(0.0);
  if (!o.quiet)
    fmt::print(stderr,
               "buckrl-actor {}: stopped after {} env steps, {} batches sent, {} dropped at send\n",
               o.actor_index, collector.env_steps(), sent, failures);
  return 0;
}

}  // namespace buckrl::actor
