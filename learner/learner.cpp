#include "learner/learner.hpp"

#include <fmt/format.h>
#include <unistd.h>

#include <chrono>
#include <deque>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <thread>
#include <vector>

#include "config/run_config.hpp"
#include "config/toml_reader.hpp"
#include "eval/compare.hpp"
#include "eval/metrics.hpp"
#include "eval/report.hpp"
#include "eval/runner.hpp"
#include "learner/actor_table.hpp"
#include "learner/index_assigner.hpp"
#include "process/write_failures.hpp"
#include "rl/checkpoint.hpp"
#include "rl/dqn.hpp"
#include "rl/learner_core.hpp"
#include "rl/policy.hpp"
#include "rl/replay.hpp"
#include "security/security.hpp"
#include "train/policy_io.hpp"
#include "train/run_folder.hpp"
#include "train/trainer.hpp"
#include "transport/topics.hpp"
#include "util/seeds.hpp"
#include "wire/wire.hpp"

namespace buckrl::learner {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

namespace {

/// One learner process: the learning core fed by the transitions topic, publishing weights,
/// stats and evaluations. Each member function is one duty of the loop in run().
class Learner {
 public:
  Learner(const LearnerOptions& o, const config::RunConfig& c)
      : o_(o),
        c_(c),
        run_id_(o.service.run_id),
        max_inserted_(o.max_inserted ? o.max_inserted : c.train.total_env_steps),
        time_limit_s_(o.time_limit_s >= 0 ? o.time_limit_s : c.train.time_limit_s),
        actions_(c.actions),
        arch_(config::architecture(c)),
        mdp_(config::mdp_fingerprint(c)),
        core_(core_config(c, o),
              rl::make_critic(arch_, actions_.features(), util::critic_seed(c.seed))),
        resumed_steps_(resume()),
        folder_(c, o.run_dir, core_.dqn().updates()),
        pp_(o.service.domain, o.service.net, "buckrl-learner"),
        topics_(pp_),
        r_batch_(transport::make_reader(pp_, topics_.batches, run_id_)),
        r_astats_(transport::make_reader(pp_, topics_.actor_stats, run_id_)),
        w_weights_(transport::make_writer(pp_, topics_.weights, run_id_)),
        w_lstats_(transport::make_writer(pp_, topics_.learner_stats, run_id_)),
        w_eval_(transport::make_writer(pp_, topics_.evals, run_id_)),
        r_join_(transport::make_reader(pp_, topics_.joins, run_id_)),
        w_assign_(transport::make_writer(pp_, topics_.assignments, run_id_)),
        assigner_(o.expected_actors),
        host_(process::host_name()),
        upd_at_stats_(core_.dqn().updates()) {
    publish_weights();  // late joiners get version 1 at once
  }

  int run() {
    if (!o_.quiet)
      fmt::print(stderr,
                 "buckrl-learner: run {} domain {}, {} [{}], replay {} , stop after {} "
                 "transitions, pid {}\n",
                 run_id_, o_.service.domain, o_.run_dir, arch_.describe(), c_.replay.capacity,
                 max_inserted_, ::getpid());
    last_stats_ = last_eval_ = Clock::now();
    try {
      train_until_stopped();
    } catch (...) {
      // Its actors stop now instead of waiting out --learner-timeout for a learner that is gone.
      publish_stats(
          std::max(1e-3, std::chrono::duration<double>(Clock::now() - last_stats_).count()), false,
          true);
      std::this_thread::sleep_for(std::chrono::milliseconds(200));  // time to deliver it
      throw;
    }
    finish();
    return 0;
  }

 private:
  void train_until_stopped() {
    while (!process::stop_flag().load()) {
      // The budget counts the run's total, a resumed run's steps included (as train --local).
      completed_ = env_steps() >= max_inserted_ || (time_limit_s_ > 0 && elapsed() > time_limit_s_);
      if (completed_) break;
      if (!core_.limiter().can_update(core_.replay().size())) r_batch_->wait(20ms);
      ingest();
      train_round();
      liveliness();
      hand_out_indices();
      retry_held();
      periodic(Clock::now());
    }
  }

  static rl::LearnerCoreConfig core_config(const config::RunConfig& c, const LearnerOptions& o) {
    rl::LearnerCoreConfig l = train::learner_core_config(c);
    l.max_owed_updates = o.max_owed_updates;
    return l;
  }
  double elapsed() const { return std::chrono::duration<double>(Clock::now() - t0_).count(); }

  void publish_weights() {
    wview_.view(core_.dqn(), run_id_, mdp_, epoch_, ++version_, wmsg_);
    // A version lost to a full reliable reader is counted; the actors take the next one.
    weights_failures_.record(w_weights_.write(wmsg_));
    last_publish_ = Clock::now();
  }

  std::uint64_t resume() {
    if (o_.resume.empty()) return 0;
    std::string note;
    const rl::CheckpointMeta m = train::resume_from(o_.resume, core_, note);
    fmt::print(stderr, "buckrl-learner: resumed {}\n", note);
    return m.env_steps;
  }
  std::uint64_t env_steps() const { return resumed_steps_ + inserted_; }

  // Every batch is taken (rl::RateLimiter: a learner that paused ingest only made the
  // keep-last queues drop batches, a fifth of a 3 M run when this did). Every sample is
  // validated before it touches the replay.
  void ingest() {
    r_batch_->take(64, [&](const buckrl_msg_TransitionBatch& b, const transport::SampleMeta& m) {
      if (!m.valid) return;
      learner::ActorInfo* a = actor(b.actor_id);
      if (!a) return;
      // Behind held batches of the same actor, in order, or the sequence would step back.
      if (learner::ActorTable::announced(*a, b.incarnation) && !held_of_.contains(b.actor_id))
        take_batch(*a, b, m.participant);
      else
        hold(b, m.participant);
    });
    retry_held();
  }

  void take_batch(learner::ActorInfo& a, const buckrl_msg_TransitionBatch& b,
                  std::uint64_t sender) {
    // The reason of a refusal, validation's or the actor table's; empty when taken.
    std::string why =
        wire::validate_batch(b, run_id_, mdp_, arch_.obs_dim, arch_.num_actions, bounds_).message();
    if (why.empty()) {
      const learner::SequenceVerdict v =
          actors_.on_batch(a, b.incarnation, b.seq, b.weights_version, sender);
      if (v.restarted && !o_.quiet)
        fmt::print(stderr, "buckrl-learner: actor {} restarted (incarnation {})\n", b.actor_id,
                   b.incarnation);
      if (v.accepted) {
        inserted_ += wire::insert_batch(
            b, [&](const rl::TransitionView& t, double p) { return core_.insert(t, p); });
        return;
      }
      why = v.why;
    } else {
      actors_.on_refused(a);
    }
    report_refusal(b.actor_id, why, sender);
  }

  // Refusals per actor, said at its first and then at most every kRefusalReportS as a count
  // since the last line, with the last reason and sender (a flood of forged batches is seen).
  void report_refusal(std::int32_t id, const std::string& why, std::uint64_t sender) {
    RefusalLog& r = refusals_[id];
    ++r.count;
    r.why = why;
    r.sender = sender;
    const double now = elapsed();
    if (r.said_s >= 0.0 && now - r.said_s < kRefusalReportS) return;
    fmt::print(stderr, "buckrl-learner: refused {} batch{} of actor {}{}: last {} (from {:x})\n",
               r.count, r.count == 1 ? "" : "es", id,
               r.said_s < 0.0 ? "" : fmt::format(" in {:.0f} s", now - r.said_s), r.why, r.sender);
    r.count = 0;
    r.said_s = now;
  }

  // A batch from an actor process whose stats have not announced it yet waits (its
  // announcement may be on its way: the two topics are not ordered), for kHoldS at most.
  void hold(const buckrl_msg_TransitionBatch& b, std::uint64_t sender) {
    if (held_.size() >= kMaxHeld) refuse_held("the queue of unannounced batches is full");
    held_.push_back(wire::copy_batch(b));
    held_.back().received_s = elapsed();
    held_.back().sender = sender;
    ++held_of_[b.actor_id];
  }

  // Removes a held batch and its count; returns the next one.
  std::deque<wire::OwnedBatch>::iterator erase_held(std::deque<wire::OwnedBatch>::iterator it) {
    const std::int32_t id = it->msg.actor_id;
    if (--held_of_[id] == 0) held_of_.erase(id);
    return held_.erase(it);
  }

  // Every held batch whose actor has announced itself is taken, in arrival order per actor
  // (one actor's held batches cannot hold up another's); those older than kHoldS are refused.
  void retry_held() {
    for (auto it = held_.begin(); it != held_.end();) {
      const buckrl_msg_TransitionBatch& b = it->msg;
      learner::ActorInfo* a = actor(b.actor_id);
      const bool ready = a && learner::ActorTable::announced(*a, b.incarnation);
      if (!ready && elapsed() - it->received_s <= kHoldS) {
        ++it;
        continue;
      }
      if (ready)
        take_batch(*a, b, it->sender);
      else
        refuse(b, "its actor never announced itself", it->sender);
      it = erase_held(it);
    }
  }

  void refuse(const buckrl_msg_TransitionBatch& b, const char* why, std::uint64_t sender) {
    if (learner::ActorInfo* a = actor(b.actor_id)) {
      actors_.on_refused(*a);
      report_refusal(b.actor_id, fmt::format("incarnation {}: {}", b.incarnation, why), sender);
    }
  }

  void refuse_held(const char* why) {
    refuse(held_.front().msg, why, held_.front().sender);
    erase_held(held_.begin());
  }

  learner::ActorInfo* actor(std::int32_t id) {
    learner::ActorInfo* a = actors_.find_or_add(id);
    if (!a && unknown_ids_++ == 0)
      fmt::print(stderr, "buckrl-learner: refusing actor id {} (the table is full or it is < 0)\n",
                 id);
    return a;
  }

  // Only what the inserts paid for, at most max_updates_per_round between two ingests.
  void train_round() {
    const Status st = core_.train(o_.max_updates_per_round, [&](std::uint64_t updates) {
      if (updates % static_cast<std::uint64_t>(o_.publish_every_updates) == 0 &&
          std::chrono::duration<double>(Clock::now() - last_publish_).count() >=
              o_.publish_interval_s)
        publish_weights();
      folder_.after_update(core_, env_steps());
    });
    if (!st.ok()) throw std::runtime_error("buckrl-learner: " + st.message());
  }

  // The stats topic's automatic liveliness tells when an actor's process is gone. Every
  // sample says so, valid or not: an actor's last stats may arrive with its instance already
  // not alive, and no invalid sample follows (two actors stopped at once went unseen).
  void liveliness() {
    r_astats_->take(16, [&](const buckrl_msg_ActorStats& s, const transport::SampleMeta& m) {
      if (m.valid) {
        learner::ActorInfo* a = actor(s.actor_id);
        if (a &&
            actors_.on_stats(*a, s.incarnation, s.host, s.pid, s.episodes, s.mean_return, s.epsilon,
                             m.writer, m.participant) &&
            !o_.quiet && m.instance_alive)
          fmt::print(stderr, "buckrl-learner: actor {} on {} (pid {}) joined\n", s.actor_id, s.host,
                     s.pid);
        assigner_.announced(s.actor_id, s.incarnation);
      }
      // An actor's last sample says it is leaving: it is gone now, not a lease later.
      const bool leaving = m.valid && s.leaving;
      if (m.instance_alive && !leaving) return;
      for (std::int32_t id : actors_.on_writer_gone(m.writer)) {
        const learner::ActorInfo& a = actors_.actors().at(id);
        if (auto inc = assigner_.release_index(id)) withdraw(*inc);
        fmt::print(stderr,
                   "buckrl-learner: actor {} on {} (pid {}) is gone ({}); training continues\n", id,
                   a.host, a.pid, leaving ? "it said it is leaving" : "liveliness lost");
      }
    });
  }

  // Actors started without an index ask on the join topic; each gets the lowest free one
  // (learner::IndexAssigner), so a restarted container takes its dead predecessor's.
  void hand_out_indices() {
    const double now_s = elapsed();
    r_join_->take(16, [&](const buckrl_msg_Join& j, const transport::SampleMeta& m) {
      if (!m.valid || run_id_ != j.run_id || j.incarnation == 0) return;
      const auto g = assigner_.assign(j.incarnation, now_s, [&](std::int32_t i) {
        const auto it = actors_.actors().find(i);
        return it != actors_.actors().end() && it->second.alive;
      });
      if (!g) {  // the table is full: the actor times out and says so
        if (refused_joins_++ == 0)
          fmt::print(stderr, "buckrl-learner: refusing joins: {} indices are handed out\n",
                     assigner_.grants());
        return;
      }
      buckrl_msg_Assignment a{};
      a.incarnation = j.incarnation;
      wire::copy_string(a.run_id, sizeof a.run_id, run_id_);
      a.actor_index = g->index;
      a.num_actors = g->num_actors;
      a.learner_epoch = epoch_;
      assign_failures_.record(w_assign_.write(a));  // unanswered, the actor asks again
      if (!o_.quiet)
        fmt::print(stderr, "buckrl-learner: gave index {} of {} to the actor on {} (pid {})\n",
                   g->index, g->num_actors, j.host, j.pid);
    });
    for (std::uint64_t inc : assigner_.expire(now_s)) withdraw(inc);
  }

  // The assignment instance of a gone actor process is disposed, so the writer's history does
  // not grow with restarts.
  void withdraw(std::uint64_t incarnation) {
    buckrl_msg_Assignment a{};
    a.incarnation = incarnation;
    wire::copy_string(a.run_id, sizeof a.run_id, run_id_);
    assign_failures_.record(w_assign_.dispose(a));
  }

  // Stats every stats_period_s and evaluations every eval_every_s. The actors run at the fill
  // rate (actor::ActorThrottle) until they hear a training rate: one is published 50 ms
  // after the first update instead of at the next half second.
  void periodic(Clock::time_point now) {
    const double dt = std::chrono::duration<double>(now - last_stats_).count();
    if (!rate_published_ && core_.dqn().updates() > 0 && !first_update_seen_) {
      first_update_seen_ = true;
      last_stats_ = now;
      upd_at_stats_ = core_.dqn().updates();
      ins_at_stats_ = inserted_;
    } else if (dt >= o_.stats_period_s || (first_update_seen_ && !rate_published_ && dt >= 0.05)) {
      publish_stats(dt);
      last_stats_ = now;
      rate_published_ = rate_published_ || first_update_seen_;
    }
    if (o_.eval_every_s > 0 &&
        std::chrono::duration<double>(now - last_eval_).count() >= o_.eval_every_s) {
      evaluate();
      last_eval_ = now;
    }
  }

  // The final evaluation of best.ckpt beside the Table II PI and the strongest baseline, in
  // eval/ and report.txt of the run folder (docker-compose runs end with it in the volume).
  void report() {
    const std::string best = folder_.best_checkpoint();
    const std::string table = train::evaluate_against_pi(best, train::paper_scenarios(),
                                                         (fs::path(o_.run_dir) / "eval").string())
                                  .tables;
    std::ofstream(fs::path(o_.run_dir) / "report.txt")
        << "run " << run_id_ << ": " << inserted_ << " transitions, " << core_.dqn().updates()
        << " updates; best checkpoint " << best << "\n"
        << table;
    fmt::print(stderr, "buckrl-learner: final report in {}/report.txt\n{}", o_.run_dir, table);
  }

  void publish_stats(double dt, bool finished = false, bool failed = false) {
    const rl::Dqn& dqn = core_.dqn();
    buckrl_msg_LearnerStats s{};
    s.finished = finished;
    s.failed = failed;
    wire::copy_string(s.run_id, sizeof s.run_id, run_id_);
    wire::copy_string(s.host, sizeof s.host, host_);
    s.pid = static_cast<int32_t>(::getpid());
    s.updates = dqn.updates();
    s.inserted = inserted_;
    s.replay_size = core_.replay().size();
    s.updates_per_s = dt > 0 ? (dqn.updates() - upd_at_stats_) / dt : 0.0;
    s.inserts_per_s = dt > 0 ? (inserted_ - ins_at_stats_) / dt : 0.0;
    const rl::UpdateMeans means = core_.take_means();
    s.loss = means.loss;
    s.mean_q = means.mean_q;
    s.weights_version = version_;
    s.rejected = actors_.refused();
    s.dropped = actors_.dropped();
    s.actors_alive = actors_.alive();
    s.actors_gone = actors_.gone();
    s.actors_sending = actors_.sending();
    s.learner_epoch = epoch_;
    s.owed_updates = core_.limiter().owed();
    s.max_owed_updates = core_.limiter().max_owed();
    stats_failures_.record(w_lstats_.write(s));
    folder_.append_curves({env_steps(), dqn.updates(), actors_.episodes(), core_.replay().size(),
                           elapsed(), s.inserts_per_s, s.updates_per_s, means,
                           actors_.mean_return(), actors_.mean_epsilon()});
    upd_at_stats_ = dqn.updates();
    ins_at_stats_ = inserted_;
  }

  // Greedy evaluation beside the PI on the paper's scenarios (RK4 switched model:
  // milliseconds), one EvalResult per scenario with the same JSON as `buckrl eval --json`; the
  // verdicts also go to evals.csv, and the first time the policy beats the PI on every metric
  // of paper-900w is logged.
  void evaluate() {
    for (const train::PaperEval& e :
         folder_.evaluate_paper(core_.dqn().online(), elapsed(), core_.dqn().updates(), version_)) {
      publish_eval(*e.scenario, eval::to_json(*e.scenario, e.results).dump());
      if (e.scenario->name == "paper-900w") log_eval(e.results, e.against_pi);
    }
  }

  void publish_eval(const eval::Scenario& sc, const std::string& json) {
    buckrl_msg_EvalResult e{};
    wire::copy_string(e.run_id, sizeof e.run_id, run_id_);
    e.weights_version = version_;
    e.updates = core_.dqn().updates();
    wire::copy_string(e.scenario, sizeof e.scenario, sc.name);
    // The IDL's unbounded string is a char*: write from an owned, writable copy.
    json_buf_.assign(json.begin(), json.end());
    json_buf_.push_back('\0');
    e.json = json_buf_.data();
    eval_failures_.record(w_eval_.write(e));
  }

  void log_eval(const std::vector<eval::Evaluated>& res, const eval::Comparison& cmp) {
    if (cmp.beats_on_every_metric() && !beaten_) {
      beaten_ = true;
      fmt::print(stderr,
                 "buckrl-learner: v{} beats the PI on every metric of paper-900w after {:.1f} s "
                 "({} updates)\n",
                 version_, elapsed(), core_.dqn().updates());
    }
    if (o_.quiet) return;
    const auto& ev = res[0].metrics.events;
    if (ev.size() > 1 && ev[1].reached)
      fmt::print(stderr,
                 "buckrl-learner: eval v{} paper-900w: 300->900 W peak {:.2f} V, IAE {:.2f} mVs "
                 "(PI {:.2f} V); against the PI {} better, {} tied, {} worse\n",
                 version_, ev[1].peak_deviation_v, ev[1].iae_v_s * 1e3,
                 res[1].metrics.events[1].peak_deviation_v, cmp.wins, cmp.ties, cmp.losses);
    else
      fmt::print(stderr, "buckrl-learner: eval v{} paper-900w: {}\n", version_,
                 eval::to_string(res[0].run.status));
  }

  void finish() {
    while (!held_.empty()) refuse_held("the run ended before its actor announced itself");
    publish_weights();
    // A run that reached its budget tells its actors to stop; one stopped by a signal does not,
    // so they wait (--learner-timeout) for a learner resuming it.
    publish_stats(std::chrono::duration<double>(Clock::now() - last_stats_).count(), completed_);
    folder_.finish(core_, env_steps());
    if (completed_ && o_.final_report) report();
    if (o_.quiet) return;
    fmt::print(stderr,
               "buckrl-learner: stopped: {} transitions in, {} updates, {} rejected, {} dropped, "
               "{:.1f} s; {}\n",
               inserted_, core_.dqn().updates(), actors_.refused(), actors_.dropped(), elapsed(),
               folder_.best_checkpoint());
    if (const std::uint64_t n = weights_failures_.count() + stats_failures_.count() +
                                eval_failures_.count() + assign_failures_.count())
      fmt::print(stderr,
                 "  unpublished: {} weights versions, {} stats, {} evaluations, {} assignments "
                 "({} in all)\n",
                 weights_failures_.count(), stats_failures_.count(), eval_failures_.count(),
                 assign_failures_.count(), n);
    for (const auto& [id, a] : actors_.actors())
      fmt::print(stderr, "  actor {} on {} pid {}: {} batches, {} dropped, {} rejected, {}\n", id,
                 a.host, a.pid, a.batches, a.dropped, a.rejected, a.alive ? "alive" : "gone");
    const train::RunFolder::Stalls& st = folder_.checkpoint_stalls();
    if (st.count > 0)
      fmt::print(stderr,
                 "  periodic checkpoints: {}, training held up {:.1f} ms each at most, {:.1f} ms "
                 "on average (written in the background)\n",
                 st.count, 1e3 * st.max_s, 1e3 * st.total_s / st.count);
  }

  const LearnerOptions& o_;
  const config::RunConfig& c_;
  const std::string run_id_;
  const std::uint64_t max_inserted_;
  const double time_limit_s_;
  const rl::ActionSpace actions_;
  const rl::Architecture arch_;
  const std::uint64_t mdp_;
  const wire::BatchBounds bounds_ = wire::batch_bounds(c_);
  rl::LearnerCore core_;
  const std::uint64_t resumed_steps_;
  train::RunFolder folder_;
  transport::Participant pp_;
  transport::Topics topics_;
  std::unique_ptr<transport::Reader<buckrl_msg_TransitionBatch>> r_batch_;
  std::unique_ptr<transport::Reader<buckrl_msg_ActorStats>> r_astats_;
  transport::Writer<buckrl_msg_Weights> w_weights_;
  transport::Writer<buckrl_msg_LearnerStats> w_lstats_;
  transport::Writer<buckrl_msg_EvalResult> w_eval_;
  std::unique_ptr<transport::Reader<buckrl_msg_Join>> r_join_;
  transport::Writer<buckrl_msg_Assignment> w_assign_;
  process::WriteFailures weights_failures_{"buckrl-learner", "weights"};
  process::WriteFailures stats_failures_{"buckrl-learner", "learner stats"};
  process::WriteFailures eval_failures_{"buckrl-learner", "evaluation"};
  process::WriteFailures assign_failures_{"buckrl-learner", "index assignment"};
  learner::IndexAssigner assigner_;
  const std::string host_;
  const Clock::time_point t0_ = Clock::now();

  wire::WeightsView wview_;
  buckrl_msg_Weights wmsg_{};
  const std::uint64_t epoch_ = wire::process_start_ns();
  std::uint64_t version_ = 0;
  // An actor's announcement can trail its first batches by seconds with DDS Security (each
  // topic's secure matching is its own): room for about 15 MB of batches.
  static constexpr std::size_t kMaxHeld = 1024;  // batches
  static constexpr double kHoldS = 5.0;
  std::deque<wire::OwnedBatch> held_;
  std::map<std::int32_t, int> held_of_;  // held batches per actor id
  struct RefusalLog {
    std::uint64_t count = 0, sender = 0;
    std::string why;
    double said_s = -1.0;  // when last said (-1: never)
  };
  static constexpr double kRefusalReportS = 5.0;
  std::map<std::int32_t, RefusalLog> refusals_;  // bounded: ids come from the bounded table
  std::uint64_t inserted_ = 0, unknown_ids_ = 0, refused_joins_ = 0;
  learner::ActorTable actors_;
  std::vector<char> json_buf_;
  bool beaten_ = false, first_update_seen_ = false, rate_published_ = false, completed_ = false;
  std::uint64_t upd_at_stats_, ins_at_stats_ = 0;
  Clock::time_point last_stats_, last_eval_, last_publish_;
};

}  // namespace

int run_learner(const LearnerOptions& o) {
  const config::RunConfig c = config::load_run_config(o.service.config, o.service.sets);
  if (Status e = transport::validate_run_id(o.service.run_id); !e.ok())
    throw config::ConfigError("--run-id: " + e.message());
  security::require_keystore(o.service.net);
  fs::create_directories(o.run_dir);
  Learner learner(o, c);
  return learner.run();
}

}  // namespace buckrl::learner
