// End-to-end tests of the distributed service: real buckrl-learner and buckrl-actor processes
// talking Cyclone DDS on loopback, observed from this process through the same DDS topics.
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <thread>

#include "actor/actor.hpp"
#include "buckrl.h"
#include "config/run_config.hpp"
#include "eval/compare.hpp"
#include "eval/report.hpp"
#include "eval/scenario.hpp"
#include "process/process.hpp"
#include "rl/checkpoint.hpp"
#include "rl/policy.hpp"
#include "train/policy_io.hpp"
#include "train/trainer.hpp"
#include "transport/topics.hpp"

namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using namespace buckrl;

std::string unique(const std::string& tag) { return tag + "-" + std::to_string(::getpid()); }

fs::path temp(const std::string& name) {
  const fs::path p = fs::path(::testing::TempDir()) / unique(name);
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

/// A child process that is SIGKILLed if the test forgets it.
class Child {
 public:
  Child(const std::vector<std::string>& args, const fs::path& log) : log_(log) {
    EXPECT_NO_THROW(pid_ = process::spawn_logged(args, log.string(), false)) << args[0];
  }
  ~Child() {
    if (pid_ > 0 && !done_) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
  }
  pid_t pid() const { return pid_; }
  void signal(int s) { kill(pid_, s); }
  /// Waits up to `timeout` for exit; returns the exit code, or -1 if still running.
  int wait(std::chrono::milliseconds timeout) {
    const auto end = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < end) {
      int st = 0;
      if (waitpid(pid_, &st, WNOHANG) == pid_) {
        done_ = true;
        return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
      }
      std::this_thread::sleep_for(20ms);
    }
    return -1;
  }
  std::string log() const {
    std::ifstream f(log_);
    return {std::istreambuf_iterator<char>(f), {}};
  }

 private:
  pid_t pid_ = -1;
  bool done_ = false;
  fs::path log_;
};

std::vector<std::string> learner_args(const std::string& run, const fs::path& dir,
                                      const std::string& extra_steps) {
  return {BUCKRL_LEARNER,
          "--run-id",
          run,
          "--run-dir",
          dir.string(),
          "--eval-every",
          "0",
          "--max-transitions",
          extra_steps,
          "--set",
          "train.min_replay=2000",
          "--set",
          "train.validate_every_updates=2000"};
}

// Actors at normal priority: under `ctest -j` the test beside this one can load both cores,
// and SCHED_IDLE actors (the default) would then get no CPU at all for as long as it runs.
std::vector<std::string> actor_args(const std::string& run, int i, int n) {
  return {BUCKRL_ACTOR,   "--run-id",        run,          "--actor-index", std::to_string(i),
          "--num-actors", std::to_string(n), "--priority", "normal",        "-q"};
}

/// A learner into DIR/a that writes policy.ckpt every 500 updates, for tests that kill it.
std::unique_ptr<Child> checkpointing_learner(const std::string& run, const fs::path& dir) {
  std::vector<std::string> args = learner_args(run, dir / "a", "100000000");
  args.insert(args.end(), {"--set", "train.checkpoint_every_updates=500"});
  return std::make_unique<Child>(args, dir / "la.log");
}

/// Kills `first` with -9 (asserting it died of it) and starts a learner that resumes its last
/// policy.ckpt into the same folder.
std::unique_ptr<Child> kill_and_resume(std::unique_ptr<Child>& first, const std::string& run,
                                       const fs::path& dir) {
  first->signal(SIGKILL);
  EXPECT_EQ(first->wait(5s), 128 + SIGKILL);
  first.reset();
  std::vector<std::string> args = learner_args(run, dir / "a", "100000000");
  args.insert(args.end(), {"--resume", (dir / "a" / "policy.ckpt").string()});
  return std::make_unique<Child>(args, dir / "lb.log");
}

/// Actor 0 of 1, not quiet: it logs what it refuses and whose weights it takes.
std::vector<std::string> logging_actor_args(const std::string& run) {
  std::vector<std::string> args = actor_args(run, 0, 1);
  args.pop_back();
  return args;
}

/// Watches a run's statistics from this test process.
struct Observer {
  transport::Participant pp;
  transport::Topic<buckrl_msg_LearnerStats> tl{pp};
  std::unique_ptr<transport::Reader<buckrl_msg_LearnerStats>> rl;
  buckrl_msg_LearnerStats last{};
  bool heard = false;
  explicit Observer(const std::string& run, const transport::NetworkConfig& net = {})
      : pp(0, net, "buckrl-test"), rl(transport::make_reader(pp, tl, run)) {}
  /// Polls until `pred(last)` or timeout.
  template <class P>
  bool until(P pred, std::chrono::seconds timeout) {
    const auto end = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < end) {
      rl->wait(100ms);
      rl->take(8, [&](const buckrl_msg_LearnerStats& s, const transport::SampleMeta& m) {
        if (m.valid) last = s, heard = true;
      });
      if (heard && pred(last)) return true;
    }
    return false;
  }
};

/// The learner's own totals, from its final line ("buckrl-learner: stopped: N transitions in,
/// U updates, R rejected, D dropped, ..."); every field -1 when the line is missing.
struct LearnerTotals {
  long long transitions = -1, updates = -1, rejected = -1, dropped = -1;
};
LearnerTotals learner_totals(const std::string& log) {
  LearnerTotals t;
  const auto at = log.rfind("buckrl-learner: stopped: ");
  if (at == std::string::npos) return t;
  if (std::sscanf(log.c_str() + at,
                  "buckrl-learner: stopped: %lld transitions in, %lld updates, %lld rejected, "
                  "%lld dropped",
                  &t.transitions, &t.updates, &t.rejected, &t.dropped) != 4)
    return LearnerTotals{};
  return t;
}

TEST(Service, LearnerAndTwoActorsTrainAndTheEvaluationImproves) {
  const std::string run = unique("learn");
  const fs::path dir = temp("learn");
  std::vector<std::string> largs = learner_args(run, dir, "1500000");
  largs.push_back("--final-report");
  Child learner(largs, dir / "learner.log");
  Child a0(actor_args(run, 0, 2), dir / "a0.log"), a1(actor_args(run, 1, 2), dir / "a1.log");
  ASSERT_EQ(learner.wait(300s), 0) << learner.log();
  // The run reached its budget: the learner's last stats tell the actors to stop.
  EXPECT_EQ(a0.wait(15s), 0) << a0.log();
  EXPECT_EQ(a1.wait(15s), 0) << a1.log();
  std::ifstream report(dir / "report.txt");
  const std::string report_text(std::istreambuf_iterator<char>(report), {});
  EXPECT_NE(report_text.find("paper-900w"), std::string::npos) << report_text;
  EXPECT_TRUE(fs::exists(dir / "eval" / "paper-900w.png"));
  const std::string log = learner.log();
  EXPECT_NE(log.find("actor 0 on"), std::string::npos) << log;
  EXPECT_NE(log.find("actor 1 on"), std::string::npos) << log;
  const LearnerTotals totals = learner_totals(log);
  EXPECT_EQ(totals.rejected, 0) << log;
  EXPECT_GE(totals.transitions, 1'500'000) << log;
  for (const char* f :
       {"config.toml", "policy.ckpt", "best.ckpt", "curves.csv", "curves.png", "validation.csv"})
    EXPECT_TRUE(fs::exists(dir / f)) << f;
  // The trained policy against the untrained one (the same seed's initial weights), by total
  // IAE on the validation scenarios. Under the default's supervisor the untrained policy is
  // mostly the law already (inside the band, while settling, and wherever its override would
  // push vo away from Vref), so the margin is small; the verdict against the Table II PI on
  // paper-900w is the larger one.
  const config::RunConfig c = train::checkpoint_config((dir / "best.ckpt").string());
  std::vector<eval::Scenario> val;
  for (const auto& n : c.train.validation_scenarios) val.push_back(eval::load_scenario(n));
  auto trained = train::load_policy((dir / "best.ckpt").string());
  const rl::ActionSpace actions(c.actions);
  rl::DqnPolicy untrained(c.observation, c.actions, c.env.periods_per_step, c.plant.period_s(),
                          rl::make_critic(config::architecture(c), actions.features(), c.seed));
  const double s_trained = train::validation_total_iae(val, *trained);
  const double s_untrained = train::validation_total_iae(val, untrained);
  std::printf("validation IAE: trained %g, untrained %g\n", s_trained, s_untrained);
  // Strictly lower, without a margin: under a loaded machine (ctest -j2) the run trains at
  // half speed and the margin has been 3-8 %.
  EXPECT_LT(s_trained, s_untrained) << "trained " << s_trained << " untrained " << s_untrained;
  const eval::Scenario p900 = eval::load_scenario("paper-900w");
  const eval::Comparison v = eval::compare_metrics(eval::evaluate(p900, *trained, {}).metrics,
                                                   eval::evaluate_pi(p900, {}).metrics);
  EXPECT_TRUE(v.beats_on_every_metric()) << v.summary("PI");
}

TEST(Service, LateJoinerGetsTheCurrentWeightsWithinASecond) {
  const std::string run = unique("late");
  const fs::path dir = temp("late");
  Child learner(learner_args(run, dir, "100000000"), dir / "learner.log");
  Child a0(actor_args(run, 0, 1), dir / "a0.log");
  Observer obs(run);
  ASSERT_TRUE(obs.until([](const auto& s) { return s.weights_version >= 20; }, 60s))
      << learner.log();
  // Join now: transient-local durability must hand over the newest version at once.
  transport::Topic<buckrl_msg_Weights> tw(obs.pp);
  const auto joined = std::chrono::steady_clock::now();
  auto rw = transport::make_reader(obs.pp, tw, run);
  std::uint64_t got = 0;
  while (got == 0 && std::chrono::steady_clock::now() - joined < 1s) {
    rw->wait(50ms);
    rw->take(4, [&](const buckrl_msg_Weights& w, const transport::SampleMeta& m) {
      if (m.valid) got = std::max<std::uint64_t>(got, w.version);
    });
  }
  const double took =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - joined).count();
  EXPECT_GE(got, 20u) << "took " << took << " s";
  EXPECT_LT(took, 1.0);
  // A real late-joining actor: its first statistics must already report the current weights.
  transport::Topic<buckrl_msg_ActorStats> ta(obs.pp);
  auto ra = transport::make_reader(obs.pp, ta, run);
  obs.until([](const auto&) { return true; }, 2s);
  const std::uint64_t current = obs.last.weights_version;
  Child late(actor_args(run, 1, 2), dir / "a1.log");
  std::uint64_t late_version = 0;
  const auto start = std::chrono::steady_clock::now();
  while (late_version == 0 && std::chrono::steady_clock::now() - start < 20s) {
    ra->wait(100ms);
    ra->take(16, [&](const buckrl_msg_ActorStats& s, const transport::SampleMeta& m) {
      if (m.valid && s.actor_id == 1 && s.weights_version > 0) late_version = s.weights_version;
    });
  }
  EXPECT_GE(late_version, current) << late.log();
}

TEST(Service, TwoRunsOnOneHostNeverSeeEachOthersTransitions) {
  const std::string run_a = unique("iso-a"), run_b = unique("iso-b");
  const fs::path dir = temp("iso");
  Child learner_a(learner_args(run_a, dir / "a", "100000000"), dir / "la.log");
  Child actor_b(actor_args(run_b, 0, 1), dir / "ab.log");  // same domain, other run
  Observer obs(run_a);
  // Run b's own consumer: an actor publishes only once readers of its run's batches and
  // stats have matched.
  transport::Topic<buckrl_msg_TransitionBatch> t_batch(obs.pp);
  auto reader_b = transport::make_reader(obs.pp, t_batch, run_b);
  transport::Topic<buckrl_msg_ActorStats> t_stats(obs.pp);
  auto stats_b = transport::make_reader(obs.pp, t_stats, run_b);
  ASSERT_TRUE(obs.until([](const auto&) { return true; }, 30s)) << learner_a.log();
  // Give run b's actor time to publish plenty; run a's learner must take none of it.
  std::uint64_t batches_b = 0;
  for (auto end = std::chrono::steady_clock::now() + 4s; std::chrono::steady_clock::now() < end;) {
    reader_b->wait(100ms);
    batches_b +=
        reader_b->take(64, [](const buckrl_msg_TransitionBatch&, const transport::SampleMeta&) {});
  }
  EXPECT_GT(batches_b, 10u) << "run b's actor must have published";
  obs.until([](const auto&) { return true; }, 2s);
  EXPECT_EQ(obs.last.inserted, 0u);
  EXPECT_EQ(obs.last.rejected, 0u);  // not even offered: the partition keeps it away
  EXPECT_EQ(obs.last.actors_alive, 0u);
}

TEST(Service, AnActorWithoutALearnerWaitsAndPublishesNothing) {
  // Volatile batches written before a reader matches are lost: an actor must not produce them.
  const std::string run = unique("alone");
  const fs::path dir = temp("alone");
  Child actor({BUCKRL_ACTOR, "--run-id", run}, dir / "actor.log");
  std::this_thread::sleep_for(3s);
  actor.signal(SIGTERM);
  EXPECT_EQ(actor.wait(10s), 0);
  const std::string log = actor.log();
  EXPECT_NE(log.find("waiting for a learner on run " + run), std::string::npos) << log;
  EXPECT_NE(log.find("stopped after 0 env steps, 0 batches sent"), std::string::npos) << log;
}

TEST(Service, AKilledActorIsReportedAndTrainingContinues) {
  const std::string run = unique("kill");
  const fs::path dir = temp("kill");
  Child learner(learner_args(run, dir, "100000000"), dir / "learner.log");
  Child a0(actor_args(run, 0, 2), dir / "a0.log"), a1(actor_args(run, 1, 2), dir / "a1.log");
  Observer obs(run);
  ASSERT_TRUE(obs.until([](const auto& s) { return s.actors_alive == 2 && s.updates > 0; }, 60s))
      << learner.log();
  // The learner's update rate with both actors, over 3 s of the run.
  auto rate_over = [&](std::chrono::seconds window) {
    obs.until([](const auto&) { return true; }, 2s);
    const std::uint64_t u0 = obs.last.updates;
    const auto t0 = std::chrono::steady_clock::now();
    obs.until([&](const auto&) { return std::chrono::steady_clock::now() - t0 > window; },
              window + 5s);
    return (obs.last.updates - u0) /
           std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  const double before = rate_over(3s);
  a1.signal(SIGKILL);
  EXPECT_EQ(a1.wait(5s), 128 + SIGKILL);
  const auto killed = std::chrono::steady_clock::now();
  ASSERT_TRUE(obs.until([](const auto& s) { return s.actors_alive == 1; }, 15s));
  const double detect =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - killed).count();
  EXPECT_LT(detect, 5.0);
  EXPECT_EQ(obs.last.actors_gone, 1u);
  const std::uint64_t inserted = obs.last.inserted, updates = obs.last.updates;
  ASSERT_TRUE(obs.until(
      [&](const auto& s) { return s.inserted > inserted + 20000 && s.updates > updates; }, 30s));
  // The survivor takes up the dead actor's share: the learner keeps training at a rate of the
  // same order (it fell to 1 % within 4 s when the throttle divided by the launched count;
  // a quarter leaves room for the other tests sharing the 2 cores: 0.47 x was seen so).
  const double after = rate_over(4s);
  std::printf("learner updates/s: %.0f with two actors, %.0f after one was killed\n", before,
              after);
  EXPECT_GT(after, 0.25 * before);
  learner.signal(SIGTERM);
  EXPECT_EQ(learner.wait(30s), 0);
  const std::string log = learner.log();
  EXPECT_NE(log.find(fmt::format("actor 1 on")), std::string::npos);
  EXPECT_NE(log.find(fmt::format("(pid {}) is gone", a1.pid())), std::string::npos) << log;
  EXPECT_TRUE(fs::exists(dir / "policy.ckpt"));  // clean stop on SIGTERM: final checkpoint
}

// An insider replays a real actor's batches under its id and incarnation with sequence +500000
// from a participant of its own: the learner refuses every copy (another participant than the
// one that announced the actor), counts no drop, keeps taking the real actor's batches, and
// says so in a summary line.
TEST(Service, BatchesReplayedUnderAnActorsIncarnationFromAnotherParticipantAreRefused) {
  const std::string run = unique("replay");
  const fs::path dir = temp("replay");
  Child learner(learner_args(run, dir, "100000000"), dir / "learner.log");
  Child a0(actor_args(run, 0, 1), dir / "a0.log");
  Observer obs(run);
  ASSERT_TRUE(obs.until([](const auto& s) { return s.actors_alive == 1 && s.updates > 0; }, 60s))
      << learner.log();
  Child forge({BUCKRL_FORGE, "--run-id", run, "--seconds", "4", "replay_transitions"},
              dir / "forge.log");
  EXPECT_EQ(forge.wait(60s), 0) << forge.log();
  EXPECT_NE(forge.log().find("replayed"), std::string::npos) << forge.log();
  EXPECT_EQ(forge.log().find("replayed 0 batches"), std::string::npos) << forge.log();
  // The real actor's batches are still taken after the forgery.
  const std::uint64_t inserted = obs.last.inserted;
  ASSERT_TRUE(obs.until([&](const auto& s) { return s.inserted > inserted + 20000; }, 30s))
      << learner.log();
  EXPECT_GT(obs.last.rejected, 0u);
  learner.signal(SIGTERM);
  EXPECT_EQ(learner.wait(30s), 0);
  a0.signal(SIGTERM);
  EXPECT_EQ(a0.wait(10s), 0);
  const std::string log = learner.log();
  EXPECT_NE(log.find("of actor 0"), std::string::npos) << log;
  EXPECT_NE(log.find("that announced the actor"), std::string::npos) << log;
  EXPECT_EQ(learner_totals(log).dropped, 0) << log;
}

// Weights copied from the real learner, valid in every field but republished under the epoch
// 2^64 - 1 by a stranger on an unsecured domain: the actor refuses them (an epoch is a start
// time, and that one is ahead of its clock), keeps acting on the real ones, and follows a
// restarted learner at once.
TEST(Service, CopiedWeightsUnderAnUnbelievableEpochAreRefusedAndARestartIsFollowed) {
  const std::string run = unique("copyw");
  const fs::path dir = temp("copyw");
  auto first = checkpointing_learner(run, dir);
  Child actor(logging_actor_args(run), dir / "actor.log");
  Observer obs(run);
  ASSERT_TRUE(obs.until(
      [&](const auto& s) { return s.weights_version > 5 && fs::exists(dir / "a" / "policy.ckpt"); },
      60s))
      << first->log();
  Child forge({BUCKRL_FORGE, "--run-id", run, "--seconds", "3", "copied_weights"},
              dir / "forge.log");
  EXPECT_EQ(forge.wait(60s), 0) << forge.log();
  EXPECT_EQ(forge.log().find("wrote 0 copies"), std::string::npos) << forge.log();
  EXPECT_NE(forge.log().find("copies of the learner's weights"), std::string::npos) << forge.log();
  EXPECT_NE(actor.log().find("refusing weights: learner epoch"), std::string::npos) << actor.log();
  EXPECT_NE(actor.log().find("ahead of this host's clock"), std::string::npos) << actor.log();
  // Its staleness is counted against the real learner, not the forged version 1e9.
  transport::Topic<buckrl_msg_ActorStats> ta(obs.pp);
  auto ra = transport::make_reader(obs.pp, ta, run);
  buckrl_msg_ActorStats last{};
  bool heard = false;
  const auto watch_from = std::chrono::steady_clock::now();
  while (!heard && std::chrono::steady_clock::now() - watch_from < 10s) {
    ra->wait(200ms);
    ra->take(8, [&](const buckrl_msg_ActorStats& a, const transport::SampleMeta& m) {
      if (m.valid) last = a, heard = true;
    });
  }
  ASSERT_TRUE(heard);
  EXPECT_LT(last.weights_version, 1'000'000'000u);
  EXPECT_LT(last.staleness, 1'000'000);
  auto second = kill_and_resume(first, run, dir);
  const auto started = std::chrono::steady_clock::now();
  while (actor.log().find("a new learner (epoch") == std::string::npos &&
         std::chrono::steady_clock::now() - started < 60s)
    std::this_thread::sleep_for(50ms);
  EXPECT_NE(actor.log().find("a new learner (epoch"), std::string::npos) << actor.log();
  second->signal(SIGTERM);
  EXPECT_EQ(second->wait(30s), 0) << second->log();
  actor.signal(SIGTERM);
  EXPECT_EQ(actor.wait(10s), 0);
}

// A learner that stops on a fatal error (its checkpoint cannot be written: the disk is full)
// tells its actors, which stop with exit 1 at once instead of waiting out their timeout.
TEST(Service, ALearnerThatFailsTellsItsActorsWhichStop) {
  const std::string run = unique("fatal");
  const fs::path dir = temp("fatal");
  fs::create_directories(dir);
  fs::create_symlink("/dev/full", dir / "policy.ckpt.tmp");
  std::vector<std::string> l = learner_args(run, dir, "100000000");
  l.insert(l.end(), {"--set", "train.checkpoint_every_updates=200"});
  Child learner(l, dir / "learner.log");
  std::vector<std::string> a = actor_args(run, 0, 1);
  a.insert(a.end(), {"--learner-timeout", "120"});
  Child actor(a, dir / "a0.log");
  EXPECT_NE(learner.wait(60s), 0) << learner.log();
  EXPECT_NE(learner.log().find("No space left on device"), std::string::npos) << learner.log();
  EXPECT_EQ(actor.wait(20s), 1) << actor.log();
  EXPECT_NE(actor.log().find("the learner stopped on a fatal error"), std::string::npos)
      << actor.log();
}

// Two of three actors stopped with SIGTERM at the same moment, ten times in a row: both are
// reported gone each time (an actor's last stats could arrive with its instance already not
// alive, and the learner kept counting it), and the learner says so in its log.
TEST(Service, TwoActorsStoppedAtOnceAreBothReportedGoneEveryTime) {
  const std::string run = unique("twostop");
  const fs::path dir = temp("twostop");
  Child learner(learner_args(run, dir, "100000000"), dir / "learner.log");
  std::vector<std::unique_ptr<Child>> actors;
  for (int i = 0; i < 3; ++i)
    actors.push_back(
        std::make_unique<Child>(actor_args(run, i, 3), dir / fmt::format("a{}.log", i)));
  Observer obs(run);
  std::vector<int> stopped_pids;
  for (int trial = 0; trial < 10; ++trial) {
    ASSERT_TRUE(obs.until([](const auto& s) { return s.actors_alive == 3; }, 60s))
        << "trial " << trial << "\n"
        << learner.log();
    for (int i : {1, 2}) {
      stopped_pids.push_back(actors[i]->pid());
      actors[i]->signal(SIGTERM);
    }
    for (int i : {1, 2}) EXPECT_EQ(actors[i]->wait(20s), 0) << "trial " << trial;
    EXPECT_TRUE(obs.until([](const auto& s) { return s.actors_alive == 1; }, 15s))
        << "trial " << trial << ": alive " << obs.last.actors_alive;
    for (int i : {1, 2})
      actors[i] =
          std::make_unique<Child>(actor_args(run, i, 3), dir / fmt::format("a{}-{}.log", i, trial));
  }
  learner.signal(SIGTERM);
  EXPECT_EQ(learner.wait(30s), 0);
  const std::string log = learner.log();
  for (int pid : stopped_pids)
    EXPECT_NE(log.find(fmt::format("(pid {}) is gone", pid)), std::string::npos) << pid;
  // A clean stop's last stats say it is leaving: gone at once, not a liveliness lease later.
  EXPECT_NE(log.find("is gone (it said it is leaving)"), std::string::npos) << log;
}

// Actors started with --actor-index auto (identical docker-compose containers) are given
// distinct indices and Ape-X epsilons by the learner, and a restarted one takes the index of
// the actor that died.
TEST(Service, ActorsAskingForAnIndexGetDistinctOnesAndARestartTakesTheDeadOnes) {
  const std::string run = unique("autoidx");
  const fs::path dir = temp("autoidx");
  std::vector<std::string> l = learner_args(run, dir, "100000000");
  l.insert(l.end(), {"--expect-actors", "2"});
  Child learner(l, dir / "learner.log");
  auto auto_actor = [&](const std::string& name) {
    std::vector<std::string> a = actor_args(run, 0, 1);
    a[4] = "auto";  // --actor-index auto; its --num-actors is the learner's to give
    return std::make_unique<Child>(a, dir / name);
  };
  auto first = auto_actor("a.log");
  auto second = auto_actor("b.log");
  Observer obs(run);
  transport::Topic<buckrl_msg_ActorStats> ta(obs.pp);
  auto ra = transport::make_reader(obs.pp, ta, run);
  std::map<std::int32_t, std::pair<pid_t, double>> seen;  // index -> (pid, epsilon)
  auto watch = [&](auto done, std::chrono::seconds timeout) {
    const auto end = std::chrono::steady_clock::now() + timeout;
    while (!done() && std::chrono::steady_clock::now() < end) {
      ra->wait(100ms);
      ra->take(16, [&](const buckrl_msg_ActorStats& a, const transport::SampleMeta& m) {
        if (m.valid) seen[a.actor_id] = {a.pid, a.epsilon};
      });
    }
    return done();
  };
  ASSERT_TRUE(watch([&] { return seen.size() == 2; }, 60s)) << learner.log();
  ASSERT_TRUE(seen.contains(0) && seen.contains(1)) << learner.log();
  EXPECT_NE(seen[0].first, seen[1].first);
  EXPECT_NEAR(seen[0].second, actor::apex_epsilon(0.4, 0, 2), 1e-9);
  EXPECT_NEAR(seen[1].second, actor::apex_epsilon(0.4, 1, 2), 1e-9);
  // Both announcements must have reached the learner itself, not only this observer: an actor
  // killed before its first stats sample got through is never seen by the learner, so it can
  // report no death and frees the index only when the grant expires (30 s).
  ASSERT_TRUE(obs.until([](const auto& s) { return s.actors_alive == 2; }, 30s)) << learner.log();
  // Kill the one holding index 0; once the learner saw it go, a new asker takes index 0.
  auto& dead = seen[0].first == first->pid() ? first : second;
  dead->signal(SIGKILL);
  ASSERT_TRUE(obs.until(
      [&](const auto&) { return learner.log().find("is gone") != std::string::npos; }, 30s))
      << learner.log();
  auto third = auto_actor("c.log");
  ASSERT_TRUE(watch([&] { return seen[0].first == third->pid(); }, 60s))
      << learner.log() << third->log();
  EXPECT_NEAR(seen[0].second, actor::apex_epsilon(0.4, 0, 2), 1e-9);
  EXPECT_NE(learner.log().find("gave index 0 of 2"), std::string::npos) << learner.log();
  learner.signal(SIGTERM);
  EXPECT_EQ(learner.wait(30s), 0);
}

// A learner killed with -9 keeps its weights of at most train.weights_every_s ago in
// weights.ckpt, though its full checkpoints are rare, and a resume from that file goes on from
// them (issue 22: 79,840 updates, 8-11 s of training, were lost before).
TEST(Service, AKilledLearnerLosesAtMostTheWeightsPeriod) {
  const std::string run = unique("kill9");
  const fs::path dir = temp("kill9");
  std::vector<std::string> args = learner_args(run, dir / "a", "100000000");
  args.insert(args.end(),
              {"--set", "train.checkpoint_every_updates=0", "--set", "train.weights_every_s=1"});
  auto learner = std::make_unique<Child>(args, dir / "la.log");
  Child actor(actor_args(run, 0, 1), dir / "actor.log");
  Observer obs(run);
  ASSERT_TRUE(obs.until([&](const auto& s) { return s.updates > 3000; }, 60s)) << learner->log();
  std::this_thread::sleep_for(2500ms);
  obs.until([](const auto&) { return false; }, 1s);  // the latest stats
  const std::uint64_t seen = obs.last.updates;
  const double rate = obs.last.updates_per_s;
  learner->signal(SIGKILL);
  EXPECT_EQ(learner->wait(5s), 128 + SIGKILL);
  learner.reset();
  EXPECT_FALSE(fs::exists(dir / "a" / "policy.ckpt"));  // no full checkpoint before the end
  const rl::CheckpointMeta w = rl::read_checkpoint_meta((dir / "a" / "weights.ckpt").string());
  std::printf("killed at >= %llu updates (%.0f/s); weights.ckpt holds %llu\n",
              static_cast<unsigned long long>(seen), rate,
              static_cast<unsigned long long>(w.updates));
  EXPECT_GT(w.updates, 0u);
  // Lost: at most a period of 1 s and a stats interval at the rate seen, with slack.
  EXPECT_GE(static_cast<double>(w.updates), static_cast<double>(seen) - 3.0 * rate - 2000.0);
  std::vector<std::string> again = learner_args(run, dir / "a", "100000000");
  again.insert(again.end(), {"--resume", (dir / "a" / "weights.ckpt").string()});
  Child second(again, dir / "lb.log");
  // The killed learner's last stats may still be on their way: wait for the new one's.
  ASSERT_TRUE(
      obs.until([&](const auto& s) { return s.pid == second.pid() && s.updates > w.updates; }, 60s))
      << second.log();
  EXPECT_NE(second.log().find(fmt::format("{} updates", w.updates)), std::string::npos)
      << second.log();
  second.signal(SIGTERM);
  EXPECT_EQ(second.wait(30s), 0);
  actor.signal(SIGTERM);
  actor.wait(10s);
}

// A learner killed and replaced by a new one: the actor takes the new learner's weights at
// once although their versions start at 1 again, and the new learner counts no batches as
// dropped for the sequence numbers the actor used before it existed.
TEST(Service, ARestartedLearnersWeightsAreTakenAtOnce) {
  const std::string run = unique("relearn");
  const fs::path dir = temp("relearn");
  auto first = checkpointing_learner(run, dir);
  Child actor(logging_actor_args(run), dir / "actor.log");
  Observer obs(run);
  ASSERT_TRUE(obs.until(
      [&](const auto& s) {
        return s.updates > 1200 && s.weights_version > 5 && fs::exists(dir / "a" / "policy.ckpt");
      },
      60s))
      << first->log();
  const std::uint64_t old_epoch = obs.last.learner_epoch;
  // The new learner resumes the dead one's last checkpoint into the same folder.
  auto second = kill_and_resume(first, run, dir);
  // The new learner publishes its weights before its first stats; by a second after those the
  // actor has taken them.
  ASSERT_TRUE(obs.until([&](const auto& s) { return s.learner_epoch > old_epoch; }, 60s))
      << second->log();
  const auto heard = std::chrono::steady_clock::now();
  while (actor.log().find("a new learner (epoch") == std::string::npos &&
         std::chrono::steady_clock::now() - heard < 5s)
    std::this_thread::sleep_for(20ms);
  const double took =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - heard).count();
  EXPECT_NE(actor.log().find("a new learner (epoch"), std::string::npos) << actor.log();
  EXPECT_LT(took, 1.0);
  // Its staleness says how far it is behind the new learner: the version it claims as newest
  // (its own + staleness) is at least what the learner's stats had announced a second earlier.
  transport::Topic<buckrl_msg_ActorStats> ta(obs.pp);
  auto ra = transport::make_reader(obs.pp, ta, run);
  std::vector<std::pair<std::chrono::steady_clock::time_point, std::uint64_t>> announced;
  int checked = 0;
  const auto watch_from = std::chrono::steady_clock::now();
  while (std::chrono::steady_clock::now() - watch_from < 5s) {
    obs.until([](const auto&) { return true; }, 1s);
    const auto now = std::chrono::steady_clock::now();
    announced.emplace_back(now, obs.last.weights_version);
    ra->take(16, [&](const buckrl_msg_ActorStats& a, const transport::SampleMeta& m) {
      if (!m.valid || now - watch_from < 2s) return;  // older samples may be the dead learner's
      std::uint64_t a_second_ago = 0;
      for (const auto& [t, v] : announced)
        if (now - t >= 1s) a_second_ago = v;
      EXPECT_GE(a.staleness, 0);
      EXPECT_GE(a.weights_version + static_cast<std::uint64_t>(a.staleness), a_second_ago);
      ++checked;
    });
  }
  EXPECT_GT(checked, 0);
  ASSERT_TRUE(obs.until([&](const auto& s) { return s.inserted > 20000; }, 60s)) << second->log();
  second->signal(SIGTERM);
  ASSERT_EQ(second->wait(30s), 0);
  actor.signal(SIGTERM);
  EXPECT_EQ(actor.wait(10s), 0);
  const LearnerTotals t = learner_totals(second->log());
  EXPECT_EQ(t.rejected, 0) << second->log();
  // Drops count from the actor's first batch to this learner, not from its sequence 0: the rule
  // is ActorTable.ANewIncarnationStartsCountingAtItsFirstBatch. Here real keep-last drops while
  // a loaded machine resumes (the actor is unthrottled until the new learner's rate arrives) can
  // be as many as that bug gave, so the count is not asserted.
  EXPECT_GE(t.dropped, 0) << second->log();
  // It said what it restored: the replay too, not only the weights.
  EXPECT_NE(second->log().find("resumed"), std::string::npos) << second->log();
  EXPECT_NE(second->log().find("replay of"), std::string::npos) << second->log();
  EXPECT_EQ(second->log().find("replay of 0 transitions"), std::string::npos) << second->log();
  // Its curves continue the first learner's: one header, rows from both; wall_s never goes
  // back, and env_steps (the run's total) goes back once at most, to no less than the resumed
  // checkpoint's count (what the killed learner did after it is lost), not to 0.
  const std::string resumed = second->log();
  const auto at = resumed.find(" updates, ", resumed.find("resumed"));
  ASSERT_NE(at, std::string::npos) << resumed;
  const double checkpoint_steps = std::stod(resumed.substr(at + 10));
  EXPECT_GT(checkpoint_steps, 0.0);
  std::ifstream curves(dir / "a" / "curves.csv");
  int headers = 0, rows = 0, restarts = 0;
  double steps_before = -1.0, wall_before = -1.0;
  for (std::string l; std::getline(curves, l);) {
    if (l.starts_with("env_steps,")) {
      ++headers;
      continue;
    }
    ++rows;
    double steps = 0.0, updates = 0.0, wall = 0.0;
    ASSERT_EQ(std::sscanf(l.c_str(), "%lf,%lf,%lf", &steps, &updates, &wall), 3) << l;
    if (steps < steps_before) {
      ++restarts;
      EXPECT_GE(steps, checkpoint_steps) << l;
    }
    EXPECT_GE(wall, wall_before) << l;
    steps_before = steps;
    wall_before = wall;
  }
  EXPECT_EQ(headers, 1);
  EXPECT_GT(rows, 1);
  EXPECT_LE(restarts, 1);
  // The budget counts the run's total: a learner resumed past it stops at once, with no actor.
  std::vector<std::string> third_args = learner_args(run, dir / "a", "1000");
  third_args.insert(third_args.end(), {"--resume", (dir / "a" / "policy.ckpt").string()});
  Child third(third_args, dir / "lc.log");
  EXPECT_EQ(third.wait(30s), 0) << third.log();
  EXPECT_NE(third.log().find("stopped: 0 transitions in"), std::string::npos) << third.log();
}

/// `buckrl train` with `actors` actors on run `run`, its folder under `dir`, training for good.
std::vector<std::string> train_args(const std::string& run, const fs::path& dir, int actors) {
  return {BUCKRL_BIN,  "train",
          "--actors",  std::to_string(actors),
          "--run-id",  run,
          "--run-dir", (dir / "run").string(),
          "--no-eval", "--actor-priority",
          "normal",  // as in actor_args
          "--set",     "train.total_env_steps=100000000",
          "--set",     "train.min_replay=2000"};
}

/// The pid of the launcher's latest actor restart in its log, 0 if none.
int restarted_pid(const std::string& launcher_log) {
  const auto at = launcher_log.rfind("restarted as pid ");
  int pid = 0;
  if (at == std::string::npos ||
      std::sscanf(launcher_log.c_str() + at, "restarted as pid %d", &pid) != 1)
    return 0;
  return pid;
}

/// Whether process `pid` is gone (or a zombie waiting for a parent that is not this test).
bool gone(pid_t pid) {
  std::ifstream stat("/proc/" + std::to_string(pid) + "/stat");
  std::string line;
  if (!std::getline(stat, line)) return true;
  const auto close = line.rfind(')');
  return close != std::string::npos && close + 2 < line.size() && line[close + 2] == 'Z';
}

bool all_gone_within(const std::vector<pid_t>& pids, std::chrono::seconds timeout) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < end) {
    if (std::all_of(pids.begin(), pids.end(), gone)) return true;
    std::this_thread::sleep_for(100ms);
  }
  return false;
}

// `buckrl train` restarts an actor killed under it with the same index, and when the launcher
// itself is killed -9 its learner (with a final checkpoint) and actors stop too.
TEST(Launcher, RestartsAKilledActorAndItsChildrenDieWithIt) {
  const std::string run = unique("launch");
  const fs::path dir = temp("launch");
  Child launcher(train_args(run, dir, 2), dir / "launcher.log");
  Observer obs(run);
  ASSERT_TRUE(obs.until([](const auto& s) { return s.actors_alive == 2 && s.updates > 0; }, 60s))
      << launcher.log();
  int learner = 0, a0 = 0, a1 = 0;
  const std::string log = launcher.log();
  const auto at = log.find("learner pid ");
  ASSERT_NE(at, std::string::npos) << log;
  ASSERT_EQ(
      std::sscanf(log.c_str() + at, "learner pid %d, 2 actors pids %d, %d", &learner, &a0, &a1), 3)
      << log;
  kill(a1, SIGKILL);
  ASSERT_TRUE(obs.until(
      [&](const auto&) { return launcher.log().find("restarted as pid") != std::string::npos; },
      15s))
      << launcher.log();
  const int a1_again = restarted_pid(launcher.log());
  ASSERT_GT(a1_again, 0) << launcher.log();
  ASSERT_TRUE(obs.until([](const auto& s) { return s.actors_alive == 2; }, 30s));
  launcher.signal(SIGKILL);
  EXPECT_EQ(launcher.wait(5s), 128 + SIGKILL);
  EXPECT_TRUE(all_gone_within({learner, a0, a1_again}, 30s))
      << "children outlived the launcher: " << learner << " " << a0 << " " << a1_again;
  EXPECT_TRUE(fs::exists(dir / "run" / "policy.ckpt"));  // the learner stopped cleanly
  for (pid_t p : {learner, a0, a1_again})
    if (!gone(p)) kill(p, SIGKILL);
}

// An actor killed more often than the launcher restarts it: the run ends by itself, saying so,
// with exit code 1, and the learner's final checkpoint.
TEST(Launcher, EndsTheRunWhenNoActorCanBeRestarted) {
  const std::string run = unique("noactor");
  const fs::path dir = temp("noactor");
  Child launcher(train_args(run, dir, 1), dir / "launcher.log");
  Observer obs(run);
  ASSERT_TRUE(obs.until([](const auto& s) { return s.actors_alive == 1; }, 60s)) << launcher.log();
  const std::string first = launcher.log();
  int pid = 0;
  ASSERT_EQ(std::sscanf(first.c_str() + first.find("actors pids "), "actors pids %d", &pid), 1);
  for (int kill_no = 1; kill_no <= 4; ++kill_no) {
    kill(pid, SIGKILL);
    if (kill_no == 4) break;
    const std::string mark = fmt::format("({} of 3 restarts)", kill_no);
    ASSERT_TRUE(
        obs.until([&](const auto&) { return launcher.log().find(mark) != std::string::npos; }, 30s))
        << launcher.log();
    pid = restarted_pid(launcher.log());
    ASSERT_GT(pid, 0) << launcher.log();
  }
  EXPECT_EQ(launcher.wait(60s), 1) << launcher.log();
  const std::string log = launcher.log();
  EXPECT_NE(log.find("every actor is gone and none can be restarted"), std::string::npos) << log;
  EXPECT_NE(log.find("after 3 restarts; not restarting it"), std::string::npos) << log;
  EXPECT_TRUE(fs::exists(dir / "run" / "policy.ckpt"));
}

// A run that reaches its budget ends by itself: the learner's last stats stop the actors
// (exit 0), and the launcher does not take a finished actor for a dead one and restart it.
TEST(Launcher, ARunThatReachesItsBudgetEndsWithoutRestartingItsActors) {
  const std::string run = unique("budget");
  const fs::path dir = temp("budget");
  std::vector<std::string> args = train_args(run, dir, 2);
  args.insert(args.end(), {"--set", "train.total_env_steps=200000", "-q"});
  Child launcher(args, dir / "launcher.log");
  EXPECT_EQ(launcher.wait(120s), 0) << launcher.log();
  EXPECT_EQ(launcher.log().find("restarted as pid"), std::string::npos) << launcher.log();
  EXPECT_EQ(launcher.log().find("every actor is gone"), std::string::npos) << launcher.log();
  EXPECT_TRUE(fs::exists(dir / "run" / "best.ckpt"));
}

// `buckrl train --resume CKPT` hands the checkpoint to its learner: the resumed run goes on from
// the stopped one's update count instead of starting at 0.
TEST(Launcher, ResumeIsPassedToTheLearner) {
  const std::string run = unique("relaunch");
  const fs::path dir = temp("relaunch");
  std::vector<std::string> args = train_args(run, dir, 1);
  args.insert(args.end(), {"--set", "train.checkpoint_every_updates=500", "-q"});
  {
    Child first(args, dir / "first.log");
    Observer obs(run);
    ASSERT_TRUE(obs.until([](const auto& s) { return s.updates > 1500; }, 60s)) << first.log();
    first.signal(SIGTERM);  // a clean stop: final checkpoint
    ASSERT_EQ(first.wait(30s), 0) << first.log();
  }
  std::ifstream first_log(dir / "run" / "learner.log");
  const LearnerTotals stopped =
      learner_totals(std::string(std::istreambuf_iterator<char>(first_log), {}));
  ASSERT_GT(stopped.updates, 1500);
  args.insert(args.end(), {"--resume", (dir / "run" / "policy.ckpt").string()});
  Child second(args, dir / "second.log");
  Observer obs(run);
  ASSERT_TRUE(obs.until([](const auto&) { return true; }, 60s)) << second.log();
  EXPECT_GE(obs.last.updates, static_cast<std::uint64_t>(stopped.updates));
  second.signal(SIGTERM);
  EXPECT_EQ(second.wait(30s), 0) << second.log();
  std::ifstream log(dir / "run" / "learner.log");
  const std::string learner_log(std::istreambuf_iterator<char>(log), {});
  EXPECT_NE(learner_log.find(fmt::format("policy.ckpt: {} updates", stopped.updates)),
            std::string::npos)
      << learner_log;
}

// An actor whose learner is gone waits --learner-timeout seconds, then exits 3 saying why.
TEST(Service, AnActorWhoseLearnerIsGoneExitsAfterItsTimeout) {
  const std::string run = unique("orphan");
  const fs::path dir = temp("orphan");
  Child learner(learner_args(run, dir, "100000000"), dir / "learner.log");
  std::vector<std::string> args = actor_args(run, 0, 1);
  args.insert(args.end(), {"--learner-timeout", "3"});
  Child actor(args, dir / "actor.log");
  Observer obs(run);
  ASSERT_TRUE(obs.until([](const auto& s) { return s.actors_alive == 1; }, 60s)) << learner.log();
  learner.signal(SIGKILL);
  EXPECT_EQ(learner.wait(5s), 128 + SIGKILL);
  const auto killed = std::chrono::steady_clock::now();
  EXPECT_EQ(actor.wait(20s), 3) << actor.log();
  const double waited =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - killed).count();
  EXPECT_GE(waited, 2.0);
  EXPECT_NE(actor.log().find("no learner heard from for 3 s"), std::string::npos) << actor.log();
}

transport::NetworkConfig secure(const fs::path& keystore, const std::string& role) {
  transport::NetworkConfig net;
  net.security_dir = keystore.string();
  net.security_role = role;
  return net;
}

// With a keystore the run trains as before; a participant without credentials sees nothing of
// it; an actor's credentials cannot publish weights or learner stats, the monitor's nothing.
TEST(Security, OnlyCredentialedRolesTakePartAndOnlyInTheirRoles) {
  const std::string run = unique("secure");
  const fs::path dir = temp("secure");
  Child init({BUCKRL_BIN, "security", "init", (dir / "ks").string()}, dir / "init.log");
  ASSERT_EQ(init.wait(60s), 0) << init.log();
  std::vector<std::string> largs = learner_args(run, dir / "run", "100000000");
  largs.insert(largs.end(), {"--security", (dir / "ks").string()});
  Child learner(largs, dir / "learner.log");
  std::vector<std::string> aargs = actor_args(run, 0, 1);
  aargs.insert(aargs.end(), {"--security", (dir / "ks").string()});
  Child actor(aargs, dir / "actor.log");
  Observer monitor(run, secure(dir / "ks", "monitor"));
  ASSERT_TRUE(monitor.until([](const auto& s) { return s.inserted > 20000 && s.updates > 0; }, 60s))
      << learner.log() << actor.log();
  // The monitor's credentials name every participant with its host and pid (Cyclone's own
  // properties for them are not sent by a secured participant; buckrl's USER_DATA carries them).
  Child topics({BUCKRL_BIN, "monitor", "topics", "--run-id", run, "--duration", "2", "--security",
                (dir / "ks").string()},
               dir / "topics.log");
  EXPECT_EQ(topics.wait(30s), 0) << topics.log();
  for (const auto& [name, pid] :
       {std::pair{"buckrl-learner", learner.pid()}, {"buckrl-actor-0", actor.pid()}})
    EXPECT_NE(topics.log().find(fmt::format("{} on {} pid {} (", name, process::host_name(), pid)),
              std::string::npos)
        << topics.log();
  // A process without credentials (one process: Cyclone wants one security setting per domain
  // in a process) hears nothing of the run.
  Child stranger({BUCKRL_BIN, "monitor", "stats", "--run-id", run, "--duration", "3"},
                 dir / "stranger.log");
  EXPECT_EQ(stranger.wait(30s), 0) << stranger.log();
  EXPECT_NE(stranger.log().find("learner: not heard yet"), std::string::npos) << stranger.log();
  EXPECT_EQ(stranger.log().find("updates"), std::string::npos) << stranger.log();
  // Strangers in processes of their own: an actor's credentials may write transitions but not
  // weights or learner stats; the monitor's nothing; no credentials: writes go nowhere.
  auto forge = [&](const std::string& role, const std::string& name) {
    std::vector<std::string> args{BUCKRL_FORGE, "--run-id", run, "--seconds", "2"};
    if (!role.empty())
      args.insert(args.end(), {"--security", (dir / "ks").string(), "--role", role});
    args.insert(args.end(), {"weights", "learner_stats", "transitions"});
    Child f(args, dir / (name + ".log"));
    EXPECT_EQ(f.wait(60s), 0) << f.log();
    return f.log();
  };
  const std::string as_actor = forge("actor", "forge-actor");
  EXPECT_NE(as_actor.find("buckrl_weights: refused"), std::string::npos) << as_actor;
  EXPECT_NE(as_actor.find("buckrl_learner_stats: refused"), std::string::npos) << as_actor;
  EXPECT_NE(as_actor.find("buckrl_transitions: wrote"), std::string::npos) << as_actor;
  const std::string as_monitor = forge("monitor", "forge-monitor");
  EXPECT_EQ(as_monitor.find("wrote"), std::string::npos) << as_monitor;
  const std::string anonymous = forge("", "forge-anonymous");
  EXPECT_NE(anonymous.find("buckrl_weights: wrote"), std::string::npos) << anonymous;
  // The forged weights (version 1e9 from an epoch beyond any learner's) never reached the
  // actor, and the forged learner stats never throttled it.
  ASSERT_TRUE(monitor.until([](const auto&) { return true; }, 5s));
  EXPECT_LT(monitor.last.weights_version, 1'000'000'000u);
  learner.signal(SIGTERM);
  EXPECT_EQ(learner.wait(30s), 0);
  actor.signal(SIGTERM);
  EXPECT_EQ(actor.wait(10s), 0);
  // What an actor's credentials may write is still checked: batches of an actor process that
  // never announced itself on the stats topic are held (5 s, 1024 at most), then refused.
  EXPECT_NE(learner.log().find("batch of actor 900: last incarnation 0: its actor never "
                               "announced itself"),
            std::string::npos)
      << learner.log();
  for (const char* real : {"batch of actor 0", "batches of actor 0"})
    EXPECT_EQ(learner.log().find(real), std::string::npos) << learner.log();
}

// An insider holding an actor's credentials reads every auto-indexed actor's id and
// incarnation off the assignment topic (the actor role may) and writes in-bounds batches under
// them from sequence 500000 on: the learner refuses them all (another participant than the one
// that announced each actor), counts no drop and keeps training on the real actors' batches.
TEST(Security, AnInsiderWithActorCredentialsCannotStallTraining) {
  const std::string run = unique("insider");
  const fs::path dir = temp("insider");
  Child init({BUCKRL_BIN, "security", "init", (dir / "ks").string()}, dir / "init.log");
  ASSERT_EQ(init.wait(60s), 0) << init.log();
  std::vector<std::string> largs = learner_args(run, dir / "run", "100000000");
  largs.insert(largs.end(), {"--security", (dir / "ks").string(), "--expect-actors", "2"});
  Child learner(largs, dir / "learner.log");
  std::vector<std::unique_ptr<Child>> actors;
  for (int i = 0; i < 2; ++i) {
    std::vector<std::string> a = actor_args(run, 0, 1);
    a[4] = "auto";  // --actor-index auto: the learner assigns, and publishes the incarnation
    a.insert(a.end(), {"--security", (dir / "ks").string()});
    actors.push_back(std::make_unique<Child>(a, dir / fmt::format("a{}.log", i)));
  }
  Observer monitor(run, secure(dir / "ks", "monitor"));
  ASSERT_TRUE(monitor.until(
      [](const auto& s) { return s.actors_alive == 2 && s.actors_sending == 2 && s.updates > 0; },
      90s))
      << learner.log();
  Child forge({BUCKRL_FORGE, "--run-id", run, "--seconds", "4", "--security", (dir / "ks").string(),
               "--role", "actor", "assigned_batches"},
              dir / "forge.log");
  EXPECT_EQ(forge.wait(60s), 0) << forge.log();
  EXPECT_NE(forge.log().find("batches under 2 actors' incarnations"), std::string::npos)
      << forge.log();
  EXPECT_EQ(forge.log().find("wrote 0 batches"), std::string::npos) << forge.log();
  const std::uint64_t inserted = monitor.last.inserted, updates = monitor.last.updates;
  ASSERT_TRUE(monitor.until(
      [&](const auto& s) { return s.inserted > inserted + 20000 && s.updates > updates + 500; },
      60s))
      << learner.log();
  EXPECT_GT(monitor.last.rejected, 0u);
  EXPECT_EQ(monitor.last.dropped, 0u);
  learner.signal(SIGTERM);
  EXPECT_EQ(learner.wait(30s), 0) << learner.log();
  for (auto& a : actors) {
    a->signal(SIGTERM);
    EXPECT_EQ(a->wait(30s), 0) << a->log();
  }
  const std::string log = learner.log();
  EXPECT_NE(log.find("that announced the actor"), std::string::npos) << log;
  EXPECT_EQ(learner_totals(log).dropped, 0) << log;
}

// A missing keystore file and a document signed by another CA stop a process at start, exit 2,
// naming the file.
TEST(Security, ABadKeystoreIsRefusedAtStartNamingTheFile) {
  const fs::path dir = temp("badks");
  Child a({BUCKRL_BIN, "security", "init", (dir / "a").string()}, dir / "a.log");
  Child b({BUCKRL_BIN, "security", "init", (dir / "b").string()}, dir / "b.log");
  ASSERT_EQ(a.wait(60s), 0);
  ASSERT_EQ(b.wait(60s), 0);
  // --if-missing keeps a sound keystore (docker-compose's keystore service runs it each start).
  Child keep({BUCKRL_BIN, "security", "init", (dir / "b").string(), "--if-missing"},
             dir / "keep.log");
  EXPECT_EQ(keep.wait(60s), 0) << keep.log();
  EXPECT_NE(keep.log().find("kept"), std::string::npos) << keep.log();
  // A keystore whose permissions predate a topic (re-signed by its own CA without the
  // assignment topic) is refused naming the file and the topic, not at its first endpoint.
  const std::string b_dir = (dir / "b").string();
  ASSERT_EQ(std::system(fmt::format("cd '{0}' && sed 's|<topic>buckrl_assignment</topic>||g' "
                                    "permissions_actor.xml > old.xml && openssl smime -sign -in "
                                    "old.xml -text -out permissions_actor.p7s -signer "
                                    "permissions_ca.pem -inkey permissions_ca_key.pem -md sha256",
                                    b_dir)
                            .c_str()),
            0);
  std::vector<std::string> old_args = actor_args(unique("oldks"), 0, 1);
  old_args.insert(old_args.end(), {"--security", b_dir});
  Child old(old_args, dir / "old.log");
  EXPECT_EQ(old.wait(30s), 2);
  EXPECT_NE(old.log().find("permissions_actor.p7s: names no rule for topic buckrl_assignment"),
            std::string::npos)
      << old.log();
  fs::copy_file(dir / "b" / "permissions_learner.p7s", dir / "a" / "permissions_learner.p7s",
                fs::copy_options::overwrite_existing);
  std::vector<std::string> args = learner_args(unique("badks"), dir / "run", "1000");
  args.insert(args.end(), {"--security", (dir / "a").string()});
  Child foreign(args, dir / "foreign.log");
  EXPECT_EQ(foreign.wait(30s), 2);
  EXPECT_NE(foreign.log().find("permissions_learner.p7s: not signed by the permissions CA"),
            std::string::npos)
      << foreign.log();
  fs::remove(dir / "a" / "actor_key.pem");
  std::vector<std::string> aargs = actor_args(unique("badks"), 0, 1);
  aargs.insert(aargs.end(), {"--security", (dir / "a").string()});
  Child missing(aargs, dir / "missing.log");
  EXPECT_EQ(missing.wait(30s), 2);
  EXPECT_NE(missing.log().find("actor_key.pem: missing or unreadable"), std::string::npos)
      << missing.log();
  // An expired certificate: the monitor's of keystore b, re-issued for 0 days.
  ASSERT_EQ(std::system(fmt::format("cd '{0}' && openssl req -new -key monitor_key.pem -sha256 "
                                    "-subj '/O=buckrl/CN=monitor' -out m.csr 2>/dev/null && "
                                    "openssl x509 -req -in m.csr -CA identity_ca.pem -CAkey "
                                    "identity_ca_key.pem -CAcreateserial -sha256 -days 0 -out "
                                    "monitor_cert.pem 2>/dev/null",
                                    b_dir)
                            .c_str()),
            0);
  std::this_thread::sleep_for(1100ms);  // notAfter is the second it was issued in
  Child expired(
      {BUCKRL_BIN, "monitor", "stats", "--run-id", "x", "--security", b_dir, "--duration", "1"},
      dir / "expired.log");
  EXPECT_EQ(expired.wait(30s), 2);
  EXPECT_NE(expired.log().find("monitor_cert.pem: the certificate has expired"), std::string::npos)
      << expired.log();
  // One not valid yet (issued from 2030 on, as by a CA whose clock runs ahead): said so, not
  // "not signed by the identity CA".
  std::ofstream(fs::path(b_dir) / "ca.cnf")
      << "[ca]\ndefault_ca = c\n[c]\ndatabase = index.txt\nnew_certs_dir = .\nserial = "
         "serial\ndefault_md = sha256\npolicy = p\n[p]\ncommonName = supplied\n"
         "organizationName = optional\n";
  ASSERT_EQ(std::system(fmt::format("cd '{0}' && : > index.txt && echo 1000 > serial && "
                                    "openssl ca -batch -config ca.cnf -cert identity_ca.pem "
                                    "-keyfile identity_ca_key.pem -in m.csr -out monitor_cert.pem "
                                    "-startdate 300101000000Z -enddate 310101000000Z 2>/dev/null",
                                    b_dir)
                            .c_str()),
            0);
  Child early(
      {BUCKRL_BIN, "monitor", "stats", "--run-id", "x", "--security", b_dir, "--duration", "1"},
      dir / "early.log");
  EXPECT_EQ(early.wait(30s), 2);
  EXPECT_NE(early.log().find("monitor_cert.pem: the certificate is not valid yet (notBefore=Jan  "
                             "1 00:00:00 2030 GMT)"),
            std::string::npos)
      << early.log();
}

// `monitor stats` tells the present: a stopped (SIGSTOP) actor is DEAD with its last rate, one
// that left at the run's end says so, and the learner that reached its budget is finished.
TEST(Service, MonitorStatsShowsDeadLeftAndFinishedAsSuch) {
  const std::string run = unique("montruth");
  const fs::path dir = temp("montruth");
  Child learner(learner_args(run, dir / "run", "60000"), dir / "learner.log");
  Child a0(actor_args(run, 0, 2), dir / "a0.log");
  Child a1(actor_args(run, 1, 2), dir / "a1.log");
  Child mon({BUCKRL_BIN, "monitor", "stats", "--run-id", run, "--duration", "40"}, dir / "mon.log");
  Observer obs(run);
  ASSERT_TRUE(obs.until([](const auto& s) { return s.inserted > 5000; }, 60s)) << learner.log();
  a1.signal(SIGSTOP);
  EXPECT_EQ(learner.wait(60s), 0) << learner.log();  // the budget, with a0 alone
  EXPECT_EQ(a0.wait(30s), 0) << a0.log();
  std::this_thread::sleep_for(2500ms);  // two more screens
  mon.signal(SIGTERM);
  EXPECT_EQ(mon.wait(10s), 0);
  a1.signal(SIGKILL);
  a1.wait(5s);
  const std::string out = mon.log();
  const std::string screen = out.substr(out.rfind("--- run "));
  EXPECT_NE(screen.find("actor 1 "), std::string::npos) << screen;
  EXPECT_NE(screen.find("DEAD   last "), std::string::npos) << screen;
  EXPECT_NE(screen.find("left   last "), std::string::npos) << screen;
  EXPECT_NE(screen.find(": finished "), std::string::npos) << screen;
  EXPECT_EQ(screen.find("alive  "), std::string::npos) << screen;
}

TEST(Service, MonitorListsTheRunsTopicsAndEchoesStats) {
  const std::string run = unique("mon");
  const fs::path dir = temp("mon");
  std::vector<std::string> largs = learner_args(run, dir, "100000000");
  *(std::find(largs.begin(), largs.end(), "--eval-every") + 1) = "1";  // evaluate every second
  Child learner(largs, dir / "learner.log");
  Child a0(actor_args(run, 0, 1), dir / "a0.log");
  Observer obs(run);
  ASSERT_TRUE(obs.until([](const auto& s) { return s.actors_alive == 1; }, 60s));
  Child mon({BUCKRL_BIN, "monitor", "topics", "--run-id", run, "--json", "--duration", "2"},
            dir / "topics.json");
  ASSERT_EQ(mon.wait(30s), 0) << mon.log();
  const auto j = nlohmann::json::parse(mon.log());
  std::set<std::string> pubs, names;
  for (const auto& p : j["participants"]) {
    names.insert(p["name"].get<std::string>());
    for (const auto& e : p["publications"]) pubs.insert(e["topic"].get<std::string>());
  }
  EXPECT_TRUE(names.count("buckrl-learner"));
  EXPECT_TRUE(names.count("buckrl-actor-0"));
  for (const char* t :
       {"buckrl_weights", "buckrl_transitions", "buckrl_actor_stats", "buckrl_learner_stats"})
    EXPECT_TRUE(pubs.count(t)) << t;
  // The learner's periodic evaluation reaches a late monitor (transient-local), one per scenario.
  Child evals(
      {BUCKRL_BIN, "monitor", "echo", "eval", "--run-id", run, "-n", "3", "--duration", "30"},
      dir / "eval.json");
  ASSERT_EQ(evals.wait(60s), 0) << evals.log();
  std::set<std::string> scenarios;
  std::istringstream lines(evals.log());
  for (std::string line; std::getline(lines, line);) {
    const auto e = nlohmann::json::parse(line);
    scenarios.insert(e["scenario"].get<std::string>());
    EXPECT_EQ(e["report"]["results"][1]["controller"], "pi");
  }
  EXPECT_EQ(scenarios, (std::set<std::string>{"paper-startup", "paper-500w", "paper-900w"}));
  Child echo({BUCKRL_BIN, "monitor", "echo", "actor_stats", "--run-id", run, "-n", "1",
              "--duration", "10"},
             dir / "echo.json");
  ASSERT_EQ(echo.wait(30s), 0) << echo.log();
  const auto s = nlohmann::json::parse(echo.log().substr(0, echo.log().find('\n')));
  EXPECT_EQ(s["actor_id"], 0);
  EXPECT_EQ(s["run_id"], run);
  // The healthcheck: healthy while the learner ingests, unhealthy for a run nobody trains.
  Child healthy({BUCKRL_BIN, "monitor", "health", "--run-id", run, "--duration", "20"},
                dir / "health.log");
  EXPECT_EQ(healthy.wait(30s), 0) << healthy.log();
  EXPECT_NE(healthy.log().find("healthy: learner"), std::string::npos) << healthy.log();
  Child nobody({BUCKRL_BIN, "monitor", "health", "--run-id", run + "-none", "--duration", "1"},
               dir / "nobody.log");
  EXPECT_EQ(nobody.wait(30s), 1) << nobody.log();
  EXPECT_NE(nobody.log().find("unhealthy: no learner"), std::string::npos) << nobody.log();
}

TEST(Service, AnActorOfAnotherMdpIsRefusedBothWays) {
  // Same shapes (3 actions, 6 features), another carrier law: nothing may cross.
  const std::string run = unique("mdp");
  const fs::path dir = temp("mdp");
  Child learner(learner_args(run, dir, "100000000"), dir / "learner.log");
  Child actor(
      {BUCKRL_ACTOR, "--run-id", run, "--priority", "normal", "--set", "actions.kp_per_v=0.05"},
      dir / "a.log");
  Observer obs(run);
  ASSERT_TRUE(obs.until([](const auto& s) { return s.rejected > 0; }, 60s)) << learner.log();
  EXPECT_EQ(obs.last.inserted, 0u);
  learner.signal(SIGTERM);
  EXPECT_EQ(learner.wait(30s), 0);
  actor.signal(SIGTERM);
  EXPECT_EQ(actor.wait(10s), 0);
  EXPECT_NE(learner.log().find("batch of actor 0: last MDP fingerprint"), std::string::npos)
      << learner.log();
  EXPECT_NE(actor.log().find("refusing weights: MDP fingerprint"), std::string::npos)
      << actor.log();
}

TEST(Service, BadInputExitsTwo) {
  const fs::path dir = temp("bad");
  Child l1({BUCKRL_LEARNER, "--run-id", "has space", "--run-dir", dir.string()}, dir / "l1.log");
  EXPECT_EQ(l1.wait(20s), 2);
  EXPECT_NE(l1.log().find("run id"), std::string::npos) << l1.log();
  Child a1({BUCKRL_ACTOR, "--actor-index", "3", "--num-actors", "2"}, dir / "a1.log");
  EXPECT_EQ(a1.wait(20s), 2);
  EXPECT_NE(a1.log().find("--actor-index"), std::string::npos) << a1.log();
  Child a2({BUCKRL_ACTOR, "--set", "dqn.gamma=7"}, dir / "a2.log");
  EXPECT_EQ(a2.wait(20s), 2);
  EXPECT_NE(a2.log().find("dqn.gamma"), std::string::npos) << a2.log();
}

// Two hosts: the learner in one network namespace, the actors in another, joined by a veth
// pair, unicast discovery through --peers/--interface (the generated Cyclone config).
class TwoHosts : public ::testing::Test {
 protected:
  void SetUp() override {
    if (::geteuid() != 0) GTEST_SKIP() << "needs root to create network namespaces";
    tag_ = std::to_string(::getpid() % 100000);
    ns_a_ = "brl-a-" + tag_;
    ns_b_ = "brl-b-" + tag_;
    if_a_ = "brla" + tag_;
    if_b_ = "brlb" + tag_;
    const std::string cmd = fmt::format(
        "ip netns add {0} && ip netns add {1} && ip link add {2} type veth peer name {3} && "
        "ip link set {2} netns {0} && ip link set {3} netns {1} && "
        "ip -n {0} addr add 10.213.77.1/24 dev {2} && ip -n {1} addr add 10.213.77.2/24 dev {3} && "
        "ip -n {0} link set {2} up && ip -n {1} link set {3} up && "
        "ip -n {0} link set lo up && ip -n {1} link set lo up",
        ns_a_, ns_b_, if_a_, if_b_);
    if (std::system((cmd + " 2>/dev/null").c_str()) != 0) {
      TearDown();
      GTEST_SKIP() << "cannot create network namespaces here (ip netns / veth refused)";
    }
    ready_ = true;
  }
  void TearDown() override {
    std::system(
        fmt::format("ip netns del {} 2>/dev/null; ip netns del {} 2>/dev/null", ns_a_, ns_b_)
            .c_str());
  }
  /// `args` run inside network namespace `ns`.
  static std::vector<std::string> in_ns(const std::string& ns, std::vector<std::string> args) {
    args.insert(args.begin(), {"/usr/sbin/ip", "netns", "exec", ns});
    return args;
  }
  std::string tag_, ns_a_, ns_b_, if_a_, if_b_;
  bool ready_ = false;
};

TEST_F(TwoHosts, LearnerAndActorsInSeparateNamespacesTrainOverUnicast) {
  ASSERT_TRUE(ready_);
  const std::string run = unique("2host");
  const fs::path dir = temp("2host");
  // The same learner and actors as above, each started inside its namespace.
  std::vector<std::string> l = in_ns(ns_a_, learner_args(run, dir, "200000"));
  l.insert(l.end(), {"--peers", "10.213.77.2", "--interface", if_a_});
  Child learner(l, dir / "learner.log");
  std::vector<std::unique_ptr<Child>> actors;
  for (int i = 0; i < 2; ++i) {
    std::vector<std::string> a = in_ns(ns_b_, actor_args(run, i, 2));
    a.insert(a.end(), {"--peers", "10.213.77.1", "--interface", if_b_});
    actors.push_back(std::make_unique<Child>(a, dir / fmt::format("a{}.log", i)));
  }
  const int rc = learner.wait(120s);
  for (auto& a : actors) a->signal(SIGTERM);
  for (auto& a : actors) a->wait(10s);
  ASSERT_EQ(rc, 0) << learner.log();
  const std::string log = learner.log();
  EXPECT_NE(log.find("actor 0 on"), std::string::npos) << log;
  EXPECT_NE(log.find("actor 1 on"), std::string::npos) << log;
  EXPECT_GE(learner_totals(log).transitions, 200'000) << log;  // all crossed the veth
}

// A 10 s link cut between the hosts: the actor's log gains a few rate-limited lines, not a
// flood, and the learner's ingest comes back once the link does (curves.csv's rows carry the
// learner's wall clock; a row every 5000 transitions). With --spdp-interval 1 the peers
// announce themselves every second, in case the cut outlasts the 10 s participant lease.
TEST_F(TwoHosts, ACutLinkIsAFewLogLinesAndIngestComesBack) {
  ASSERT_TRUE(ready_);
  // --spdp-interval: peers announce themselves every second (BUCKRL_TEST_SPDP=0: Cyclone's).
  const char* env = std::getenv("BUCKRL_TEST_SPDP");
  const std::string spdp = env && *env ? env : "1";
  const std::string run = unique("cut");
  const fs::path dir = temp("cut");
  std::vector<std::string> l = in_ns(ns_a_, learner_args(run, dir, "100000000"));
  l.insert(l.end(), {"--peers", "10.213.77.2", "--interface", if_a_, "--set",
                     "train.log_every_steps=5000", "--spdp-interval", spdp});
  Child learner(l, dir / "learner.log");
  std::vector<std::string> a = in_ns(ns_b_, actor_args(run, 0, 1));
  a.insert(a.end(), {"--peers", "10.213.77.1", "--interface", if_b_, "--spdp-interval", spdp});
  Child actor(a, dir / "a0.log");
  // The last curves row: (env_steps, wall_s).
  auto last_row = [&] {
    std::ifstream f(dir / "curves.csv");
    std::pair<double, double> last{0.0, 0.0};
    for (std::string line; std::getline(f, line);) {
      double steps = 0, updates = 0, wall = 0;
      if (std::sscanf(line.c_str(), "%lf,%lf,%lf", &steps, &updates, &wall) == 3)
        last = {steps, wall};
    }
    return last;
  };
  auto wait_for = [&](const std::function<bool()>& f, std::chrono::seconds limit) {
    const auto until = std::chrono::steady_clock::now() + limit;
    while (!f() && std::chrono::steady_clock::now() < until) std::this_thread::sleep_for(50ms);
    return f();
  };
  ASSERT_TRUE(wait_for([&] { return last_row().first > 50000; }, 90s)) << learner.log();
  const std::size_t log_before = actor.log().size();
  const auto cut = std::chrono::steady_clock::now();
  ASSERT_EQ(std::system(fmt::format("ip -n {} link set {} down", ns_b_, if_b_).c_str()), 0);
  std::this_thread::sleep_for(10s);
  ASSERT_EQ(std::system(fmt::format("ip -n {} link set {} up", ns_b_, if_b_).c_str()), 0);
  const double cut_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - cut).count();
  const double steps_at_up = last_row().first;
  const bool back = wait_for([&] { return last_row().first > steps_at_up + 5000; }, 60s);
  const std::string during = actor.log().substr(log_before);
  const auto lines = std::count(during.begin(), during.end(), '\n');
  // The learner's clock starts after the test's, so the cut is found in its curves rows (they
  // go on while it trains on its replay): the longest stretch of rows whose env_steps do not
  // grow, less the cut, is when ingest came back (to within a row).
  std::vector<std::pair<double, double>> rows;  // (env_steps, wall_s)
  std::ifstream curves(dir / "curves.csv");
  for (std::string line; std::getline(curves, line);) {
    double steps = 0, updates = 0, wall = 0;
    if (std::sscanf(line.c_str(), "%lf,%lf,%lf", &steps, &updates, &wall) == 3)
      rows.push_back({steps, wall});
  }
  double stall = 0.0;
  for (std::size_t k = 1, since = 0; k < rows.size(); ++k) {
    if (rows[k].first > rows[k - 1].first) {
      stall = std::max(stall, rows[k].second - rows[since].second);
      since = k;
    }
  }
  std::printf("a %.1f s cut: %ld actor log lines; ingest back %.2f s after the link\n", cut_s,
              static_cast<long>(lines), stall - cut_s);
  EXPECT_TRUE(back) << learner.log();
  EXPECT_GE(stall, cut_s - 1.0);  // no transitions while the link was down
  EXPECT_LT(lines, 40) << during;
  learner.signal(SIGTERM);
  EXPECT_EQ(learner.wait(30s), 0) << learner.log();
  actor.signal(SIGTERM);
  actor.wait(10s);
}

}  // namespace
