#include "learner/learner.hpp"

#include <fmt/format.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <vector>

#include "config/run_config.hpp"
#include "config/toml_reader.hpp"
#include "eval/compare.hpp"
#include "eval/metrics.hpp"
#include "eval/report.hpp"
#include "eval/runner.hpp"
#include "rl/checkpoint.hpp"
#include "rl/dqn.hpp"
#include "rl/learner_core.hpp"
#include "rl/policy.hpp"
#include "rl/replay.hpp"
#include "service/wire.hpp"
#include "train/policy_io.hpp"
#include "train/selector.hpp"
#include "train/trainer.hpp"
#include "transport/topics.hpp"

namespace buckrl::learner {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

namespace {

struct ActorInfo {
  std::string host;
  std::int32_t pid = 0;
  bool alive = false;
  std::uint64_t next_seq = 0;
  std::uint64_t dropped = 0;
  std::uint64_t rejected = 0;
  std::uint64_t batches = 0;
  std::uint64_t acting_version = 0;
  std::uint64_t episodes = 0;
  std::uint64_t stats_writer = 0;  // transport::SampleMeta::writer of its stats
};

}  // namespace

int run_learner(const LearnerOptions& o) {
  const config::RunConfig c = config::load_run_config(o.service.config, o.service.sets);
  const std::string& run_id = o.service.run_id;
  if (auto e = transport::validate_run_id(run_id); !e.empty())
    throw config::ConfigError("--run-id: " + e);
  const std::uint64_t max_inserted = o.max_inserted ? o.max_inserted : c.train.total_env_steps;
  const double time_limit = o.time_limit_s >= 0 ? o.time_limit_s : c.train.time_limit_s;
  fs::create_directories(o.run_dir);
  const std::string resolved = config::to_toml(c);
  { std::ofstream(fs::path(o.run_dir) / "config.toml") << resolved; }

  const rl::ActionSpace actions(c.actions);
  const rl::Architecture arch = config::architecture(c);
  const std::uint64_t mdp = config::mdp_fingerprint(c);
  rl::LearnerCoreConfig core_config = train::learner_core_config(c);
  core_config.max_owed_updates = o.max_owed_updates;
  rl::LearnerCore core(core_config, rl::make_critic(arch, actions.features(), c.seed));
  rl::Dqn& dqn = core.dqn();
  rl::PrioritizedReplay& replay = core.replay();
  std::uint64_t resumed_steps = 0;
  if (!o.resume.empty()) resumed_steps = rl::load_checkpoint(o.resume, dqn, &replay).env_steps;

  transport::Participant pp(o.service.domain, o.service.net, "buckrl-learner");
  transport::Topic<buckrl_msg_TransitionBatch> t_batch(pp);
  transport::Topic<buckrl_msg_Weights> t_weights(pp);
  transport::Topic<buckrl_msg_ActorStats> t_astats(pp);
  transport::Topic<buckrl_msg_LearnerStats> t_lstats(pp);
  transport::Topic<buckrl_msg_EvalResult> t_eval(pp);
  auto r_batch = transport::make_reader(pp, t_batch, run_id);
  auto r_astats = transport::make_reader(pp, t_astats, run_id);
  auto w_weights = transport::make_writer(pp, t_weights, run_id);
  auto w_lstats = transport::make_writer(pp, t_lstats, run_id);
  auto w_eval = transport::make_writer(pp, t_eval, run_id);

  service::WeightsView wview;
  buckrl_msg_Weights wmsg{};
  std::uint64_t version = 0;
  auto publish_weights = [&] {
    wview.view(dqn, run_id, mdp, ++version, wmsg);
    w_weights.write(wmsg);
  };
  publish_weights();

  std::map<std::int32_t, ActorInfo> actors;
  std::uint64_t inserted = 0, rejected = 0, dropped = 0;
  const rl::RateLimiter& limiter = core.limiter();
  const auto t0 = Clock::now();
  auto elapsed = [&] { return std::chrono::duration<double>(Clock::now() - t0).count(); };

  std::vector<eval::Scenario> paper;
  // The PI's runs do not change: evaluated once, beside every evaluation of the policy.
  std::vector<eval::Evaluated> paper_pi;
  for (const auto& name : train::paper_scenarios()) {
    paper.push_back(eval::load_scenario(name));
    paper_pi.push_back(eval::evaluate_pi(paper.back(), train::validation_options()));
  }
  train::CheckpointSelector selector(c, resolved, o.run_dir, dqn.updates());
  std::uint64_t last_ckpt = dqn.updates();
  const fs::path ckpt = fs::path(o.run_dir) / "policy.ckpt";
  auto save = [&] {
    rl::CheckpointMeta m;
    m.env_steps = resumed_steps + inserted;
    m.config_toml = resolved;
    rl::save_checkpoint(ckpt.string(), dqn, m, c.train.checkpoint_replay ? &replay : nullptr);
  };
  // Greedy evaluation beside the PI on the paper's scenarios (RK4 switched model: milliseconds),
  // one EvalResult per scenario with the same JSON as `buckrl eval --json`; the verdicts also
  // go to evals.csv, and the first time the policy beats the PI on every metric of paper-900w
  // is logged.
  std::ofstream evals(fs::path(o.run_dir) / "evals.csv");
  evals << "elapsed_s,updates,weights_version,scenario,better,tied,worse,beats_pi\n";
  bool beaten = false;
  std::vector<char> json_buf;
  auto evaluate = [&] {
    auto policy = train::greedy_policy(c, dqn.online());
    for (std::size_t k = 0; k < paper.size(); ++k) {
      const eval::Scenario& sc = paper[k];
      const std::vector<eval::Evaluated> res{
          eval::evaluate(sc, *policy, train::validation_options()), paper_pi[k]};
      const std::string json = eval::to_json(sc, res).dump();
      buckrl_msg_EvalResult e{};
      service::copy_string(e.run_id, sizeof e.run_id, run_id);
      e.weights_version = version;
      e.updates = dqn.updates();
      service::copy_string(e.scenario, sizeof e.scenario, sc.name);
      // The IDL's unbounded string is a char*: write from an owned, writable copy.
      json_buf.assign(json.begin(), json.end());
      json_buf.push_back('\0');
      e.json = json_buf.data();
      w_eval.write(e);
      const eval::Comparison cmp = eval::compare_metrics(res[0].metrics, res[1].metrics);
      evals << fmt::format("{:.1f},{},{},{},{},{},{},{}\n", elapsed(), dqn.updates(), version,
                           sc.name, cmp.wins, cmp.ties, cmp.losses,
                           cmp.beats_on_every_metric() ? 1 : 0);
      evals.flush();
      if (sc.name == "paper-900w" && cmp.beats_on_every_metric() && !beaten) {
        beaten = true;
        fmt::print(stderr,
                   "buckrl-learner: v{} beats the PI on every metric of paper-900w after {:.1f} s "
                   "({} updates)\n",
                   version, elapsed(), dqn.updates());
      }
      if (o.quiet || sc.name != "paper-900w") continue;
      const auto& ev = res[0].metrics.events;
      if (ev.size() > 1 && ev[1].reached)
        fmt::print(stderr,
                   "buckrl-learner: eval v{} paper-900w: 300->900 W peak {:.2f} V, IAE {:.2f} mVs "
                   "(PI {:.2f} V); against the PI {} better, {} tied, {} worse\n",
                   version, ev[1].peak_deviation_v, ev[1].iae_v_s * 1e3,
                   res[1].metrics.events[1].peak_deviation_v, cmp.wins, cmp.ties, cmp.losses);
      else
        fmt::print(stderr, "buckrl-learner: eval v{} paper-900w: {}\n", version,
                   eval::to_string(res[0].run.status));
    }
  };

  const std::string host = service::host_name();
  auto last_stats = Clock::now(), last_eval = Clock::now();
  bool first_update_seen = false, rate_published = false;
  std::uint64_t upd_at_stats = dqn.updates(), ins_at_stats = 0;
  std::ofstream curves(fs::path(o.run_dir) / "curves.csv");
  curves << train::kCurvesHeader << "\n";
  std::map<std::int32_t, std::pair<double, double>> actor_return_eps;  // mean return, epsilon
  std::uint64_t actor_episodes = 0;
  auto publish_stats = [&](double dt) {
    buckrl_msg_LearnerStats s{};
    service::copy_string(s.run_id, sizeof s.run_id, run_id);
    service::copy_string(s.host, sizeof s.host, host);
    s.pid = static_cast<int32_t>(::getpid());
    s.updates = dqn.updates();
    s.inserted = inserted;
    s.replay_size = replay.size();
    s.updates_per_s = dt > 0 ? (dqn.updates() - upd_at_stats) / dt : 0.0;
    s.inserts_per_s = dt > 0 ? (inserted - ins_at_stats) / dt : 0.0;
    const rl::UpdateMeans means = core.take_means();
    s.loss = means.loss;
    s.mean_q = means.mean_q;
    s.weights_version = version;
    s.rejected = rejected;
    s.dropped = dropped;
    std::uint32_t alive = 0;
    for (const auto& [id, a] : actors) alive += a.alive;
    s.actors_alive = alive;
    s.owed_updates = limiter.owed();
    s.max_owed_updates = limiter.max_owed();
    w_lstats.write(s);
    double ret = 0.0, eps = 0.0;
    for (const auto& [id, re] : actor_return_eps) ret += re.first, eps += re.second;
    const double na = std::max<double>(1.0, static_cast<double>(actor_return_eps.size()));
    curves << train::format_curves_row({inserted, dqn.updates(), actor_episodes, replay.size(),
                                        elapsed(), s.inserts_per_s, s.updates_per_s, means,
                                        ret / na, eps / na});
    curves.flush();
    upd_at_stats = dqn.updates();
    ins_at_stats = inserted;
  };

  if (!o.quiet)
    fmt::print(stderr,
               "buckrl-learner: run {} domain {}, {} [{}], replay {} , stop after {} transitions, "
               "pid {}\n",
               run_id, o.service.domain, o.run_dir, arch.describe(), c.replay.capacity,
               max_inserted, ::getpid());
  while (!service::stop_flag().load()) {
    if (inserted >= max_inserted) break;
    if (time_limit > 0 && elapsed() > time_limit) break;
    if (!limiter.can_update(replay.size())) r_batch->wait(20ms);
    // Every batch is taken (rl::RateLimiter: a learner that paused ingest only made the
    // keep-last queues drop batches, a fifth of a 3 M run when this did). Ingest: validate
    // every sample before it touches the replay.
    r_batch->take(64, [&](const buckrl_msg_TransitionBatch& b, const transport::SampleMeta& m) {
      if (!m.valid) return;
      ActorInfo& a = actors[b.actor_id];
      const std::string why =
          service::validate_batch(b, run_id, mdp, arch.obs_dim, arch.num_actions);
      if (!why.empty()) {
        ++rejected;
        if (a.rejected++ == 0)
          fmt::print(stderr, "buckrl-learner: rejected a batch from actor {}: {}\n", b.actor_id,
                     why);
        return;
      }
      if (b.seq > a.next_seq) {  // keep-last dropped batches on the way: count, carry on
        a.dropped += b.seq - a.next_seq;
        dropped += b.seq - a.next_seq;
      }
      a.next_seq = b.seq + 1;
      a.acting_version = b.weights_version;
      ++a.batches;
      inserted += service::insert_batch(
          b, [&](const rl::TransitionView& t, double p) { return core.insert(t, p); });
    });
    // Train under the rate limiter: only what the inserts paid for.
    const rl::Status trained = core.train(o.max_updates_per_round, [&](std::uint64_t updates) {
      if (updates % static_cast<std::uint64_t>(o.publish_every_updates) == 0) publish_weights();
      selector.maybe_validate(dqn, resumed_steps + inserted);
      if (c.train.checkpoint_every_updates &&
          updates - last_ckpt >= c.train.checkpoint_every_updates) {
        save();
        last_ckpt = updates;
        replay.check_and_rebuild();
      }
    });
    if (!trained.ok) throw std::runtime_error("buckrl-learner: " + trained.message);
    // Liveness: the stats topic's automatic liveliness tells when an actor's process is gone.
    r_astats->take(16, [&](const buckrl_msg_ActorStats& s, const transport::SampleMeta& m) {
      if (m.valid) {
        ActorInfo& a = actors[s.actor_id];
        if (!a.alive && !o.quiet)
          fmt::print(stderr, "buckrl-learner: actor {} on {} (pid {}) joined\n", s.actor_id, s.host,
                     s.pid);
        a.alive = true;
        a.host = s.host;
        a.pid = s.pid;
        a.stats_writer = m.writer;
        actor_return_eps[s.actor_id] = {s.mean_return, s.epsilon};
        a.episodes = s.episodes;
        actor_episodes = 0;
        for (const auto& [id2, a2] : actors) actor_episodes += a2.episodes;
        return;
      }
      if (m.instance_alive) return;
      for (auto& [id, a] : actors)
        if (a.alive && a.stats_writer == m.writer) {
          a.alive = false;
          fmt::print(stderr,
                     "buckrl-learner: actor {} on {} (pid {}) is gone (liveliness lost); training "
                     "continues\n",
                     id, a.host, a.pid);
        }
    });
    const auto now = Clock::now();
    const double dt = std::chrono::duration<double>(now - last_stats).count();
    // The actors run unthrottled until they hear a training rate: publish one 50 ms after the
    // first update instead of at the next half second, or they overshoot by a fifth of a run.
    if (!rate_published && dqn.updates() > 0 && !first_update_seen) {
      first_update_seen = true;
      last_stats = now;
      upd_at_stats = dqn.updates();
      ins_at_stats = inserted;
    } else if (dt >= o.stats_period_s || (first_update_seen && !rate_published && dt >= 0.05)) {
      publish_stats(dt);
      last_stats = now;
      rate_published = rate_published || first_update_seen;
    }
    if (o.eval_every_s > 0 &&
        std::chrono::duration<double>(now - last_eval).count() >= o.eval_every_s) {
      evaluate();
      last_eval = now;
    }
  }
  publish_weights();
  save();
  selector.validate(dqn, resumed_steps + inserted);
  if (!selector.has_best())
    fs::copy_file(ckpt, selector.best_path(), fs::copy_options::overwrite_existing);
  publish_stats(std::chrono::duration<double>(Clock::now() - last_stats).count());
  curves.close();
  train::plot_curves((fs::path(o.run_dir) / "curves.csv").string(),
                     (fs::path(o.run_dir) / "curves.png").string());
  if (!o.quiet) {
    fmt::print(stderr,
               "buckrl-learner: stopped: {} transitions in, {} updates, {} rejected, {} dropped, "
               "{:.1f} s; {}\n",
               inserted, dqn.updates(), rejected, dropped, elapsed(), selector.best_path());
    for (const auto& [id, a] : actors)
      fmt::print(stderr, "  actor {} on {} pid {}: {} batches, {} dropped, {} rejected, {}\n", id,
                 a.host, a.pid, a.batches, a.dropped, a.rejected, a.alive ? "alive" : "gone");
  }
  return 0;
}

}  // namespace buckrl::learner
