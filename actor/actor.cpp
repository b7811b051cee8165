#include "actor/actor.hpp"

#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <deque>
#include <functional>
#include <random>
#include <thread>

#include "config/run_config.hpp"
#include "config/toml_reader.hpp"
#include "rl/converter_env.hpp"
#include "rl/critic.hpp"
#include "rl/nstep.hpp"
#include "config/run_config.hpp"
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
  std::vector<rl::NStepAccumulator> nstep;
  for (int i = 0; i < n_env; ++i) nstep.emplace_back(c.dqn.n_step, c.dqn.gamma, dim);
  std::mt19937_64 rng(seed ^ 0x5bd1e995ULL);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::uniform_int_distribution<int> any(0, actions.size() - 1);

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
  std::uint64_t seq = 0, version = 0, learner_version = 0, env_steps = 0, episodes = 0;
  std::uint64_t sent = 0, failures = 0, rejected_weights = 0;
  std::deque<double> returns;
  const std::string host = service::host_name();

  env.reset_all();
  Eigen::MatrixXf prev(dim, n_env);
  rl::Matrix q_next, q_prev, q_one;
  std::vector<std::int32_t> act(n_env);
  std::vector<rl::EpisodeEnd> ended;
  ended.reserve(n_env);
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
    s.env_steps = env_steps;
    s.episodes = episodes;
    s.env_steps_per_s = sps;
    double mr = 0;
    for (double r : returns) mr += r;
    s.mean_return = returns.empty() ? 0.0 : mr / returns.size();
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

  // Per-step scratch for the initial priority |Q(s,a) - (r + discount max Q(s'))|.
  // One emitter for every lane (no allocation per step); the lane it serves is set before use.
  int emit_lane = 0;
  bool emit_term = false, emit_trunc = false;
  const std::function<void(const rl::NStepTransition&)> emit = [&](const rl::NStepTransition& t) {
    const Eigen::Map<const rl::Matrix> s(t.obs, dim, 1), s2(t.next_obs, dim, 1);
    online->q_all(s, q_one);
    target->q_all(s2, q_next);
    const float y = t.reward + t.discount * q_next.col(0).maxCoeff();
    const float p = std::abs(q_one(t.action, 0) - y);
    builder.add(t, std::isfinite(p) ? p : 0.0f, emit_term && t.discount == 0.0f, emit_trunc,
                lane_plant[emit_lane]);
    if (builder.full()) flush();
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
    if (o.max_env_steps && env_steps >= o.max_env_steps) break;
    poll_weights();
    poll_learner();
    const double sleep_s = throttle.charge(
        std::chrono::duration<double>(Clock::now() - throttle_epoch).count(), n_env);
    if (sleep_s > 0.0) std::this_thread::sleep_for(std::chrono::duration<double>(sleep_s));
    prev = env.last().obs;
    online->q_all(prev, q_prev);
    for (int i = 0; i < n_env; ++i) {
      Eigen::Index a;
      q_prev.col(i).maxCoeff(&a);
      act[i] = unit(rng) < epsilon ? any(rng) : static_cast<std::int32_t>(a);
    }
    ended.clear();
    env.step(act, &ended);
    const rl::EnvStep& st = env.last();
    for (int i = 0; i < n_env; ++i) {
      emit_lane = i;
      emit_term = st.terminated[i];
      emit_trunc = st.truncated[i];
      nstep[i].add(prev.col(i).data(), act[i], st.reward[i], st.final_obs.col(i).data(),
                   st.terminated[i], st.truncated[i], emit);
    }
    for (const auto& e : ended) {
      lane_plant[e.lane] = builder.add_plant(env.plant(e.lane));  // the lane's new episode
      returns.push_back(e.return_sum);
      if (returns.size() > 100) returns.pop_front();
      ++episodes;
    }
    env_steps += n_env;
    const auto now = Clock::now();
    const double dt = std::chrono::duration<double>(now - last_stats).count();
    if (dt >= o.stats_period_s) {
      publish_stats((env_steps - steps_at_stats) / dt);
      last_stats = now;
      steps_at_stats = env_steps;
    }
  }
  flush();
  publish_stats(0.0);
  if (!o.quiet)
    fmt::print(stderr,
               "buckrl-actor {}: stopped after {} env steps, {} batches sent, {} dropped at send\n",
               o.actor_index, env_steps, sent, failures);
  return 0;
}

}  // namespace buckrl::actor
