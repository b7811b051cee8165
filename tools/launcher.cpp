#include "tools/launcher.hpp"

#include <fmt/format.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <map>
#include <thread>

#include "buckrl.h"
#include "config/run_config.hpp"
#include "config/toml_reader.hpp"
#include "security/security.hpp"
#include "tools/progress.hpp"
#include "train/trainer.hpp"
#include "transport/topics.hpp"

namespace buckrl::tools {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

std::string executable_dir() {
  std::error_code ec;
  const fs::path self = fs::read_symlink("/proc/self/exe", ec);
  return ec ? std::string(".") : self.parent_path().string();
}

namespace {

std::string exit_text(int status) {
  if (WIFEXITED(status)) return fmt::format("exit code {}", WEXITSTATUS(status));
  if (WIFSIGNALED(status)) return fmt::format("signal {}", WTERMSIG(status));
  return "an unknown status";
}

std::vector<std::string> service_args(const process::ServiceOptions& s) {
  std::vector<std::string> a;
  if (!s.config.empty()) a.insert(a.end(), {"--config", s.config});
  for (const auto& kv : s.sets) a.insert(a.end(), {"--set", kv});
  a.insert(a.end(), {"--run-id", s.run_id, "--domain", std::to_string(s.domain)});
  if (!s.net.peers.empty()) {
    std::string p;
    for (const auto& x : s.net.peers) p += (p.empty() ? "" : ",") + x;
    a.insert(a.end(), {"--peers", p});
  }
  if (!s.net.interface.empty()) a.insert(a.end(), {"--interface", s.net.interface});
  if (s.net.multicast) a.push_back("--multicast");
  if (s.net.spdp_interval_s > 0)
    a.insert(a.end(), {"--spdp-interval", fmt::format("{}", s.net.spdp_interval_s)});
  if (!s.net.security_dir.empty()) a.insert(a.end(), {"--security", s.net.security_dir});
  return a;
}

/// One `buckrl train` run: the learner and the actors it starts, watched until the learner
/// stops. Dead actors are restarted with the same index (RLlib's recreate-failed-workers), at
/// most kMaxRestarts times each; when none is left the run is stopped.
class Launch {
 public:
  static constexpr int kMaxRestarts = 3;

  Launch(const LaunchOptions& o, const config::RunConfig& c)
      : o_(o), c_(c), bin_(executable_dir()), actors_(static_cast<std::size_t>(o.num_actors)) {}

  int run() {
    // Children get SIGTERM if this process dies, even by kill -9 (process::die_with_parent).
    setenv(process::kParentPidEnv, std::to_string(::getpid()).c_str(), 1);
    std::vector<std::string> largs{bin_ + "/buckrl-learner", "--run-dir", o_.run_dir};
    for (auto& a : service_args(o_.service)) largs.push_back(a);
    if (o_.time_limit_s > 0)
      largs.insert(largs.end(), {"--time-limit", fmt::format("{}", o_.time_limit_s)});
    if (!o_.resume.empty()) largs.insert(largs.end(), {"--resume", o_.resume});
    learner_ = process::spawn_logged(largs, (fs::path(o_.run_dir) / "learner.log").string(), false);
    std::string pids;
    for (int i = 0; i < o_.num_actors; ++i) {
      actors_[i].pid = start_actor(i, false);
      pids += fmt::format("{}{}", i ? ", " : "", actors_[i].pid);
    }
    fmt::print(stderr,
               "buckrl train: run {} in {}: learner pid {}, {} actors pids {} (logs in the run "
               "folder)\n",
               o_.service.run_id, o_.run_dir, learner_, o_.num_actors, pids);
    watch();
    for (auto& a : actors_)
      if (a.pid > 0) kill(a.pid, SIGTERM);
    for (auto& a : actors_)
      if (a.pid > 0) waitpid(a.pid, nullptr, 0);
    return finish();
  }

 private:
  struct ActorProcess {
    pid_t pid = -1;  ///< -1 once it is gone for good
    int restarts = 0;
    bool finished = false;  ///< exited 0: the learner's last stats said the run is over
  };

  pid_t start_actor(int i, bool append) {
    std::vector<std::string> args{
        bin_ + "/buckrl-actor",        "--actor-index", std::to_string(i), "--num-actors",
        std::to_string(o_.num_actors), "--priority",    o_.actor_priority};
    for (auto& a : service_args(o_.service)) args.push_back(a);
    return process::spawn_logged(
        args, (fs::path(o_.run_dir) / fmt::format("actor-{}.log", i)).string(), append);
  }

  // Until the learner exits: forward Ctrl-C, restart dead actors, show progress.
  void watch() {
    transport::NetworkConfig net = o_.service.net;
    net.security_role = "monitor";  // the display only reads
    transport::Participant pp(o_.service.domain, net, "buckrl-train");
    transport::Topic<buckrl_msg_LearnerStats> t_l(pp);
    transport::Topic<buckrl_msg_ActorStats> t_a(pp);
    auto r_l = transport::make_reader(pp, t_l, o_.service.run_id);
    auto r_a = transport::make_reader(pp, t_a, o_.service.run_id);
    for (;;) {
      if ((process::stop_flag().load() || no_actor_left_) && !stopping_) {
        display_.note("buckrl train: stopping (final checkpoint follows)");
        kill(learner_, SIGTERM);
        stopping_ = true;
      }
      if (waitpid(learner_, &learner_status_, WNOHANG) == learner_) break;
      if (!stopping_) check_actors();
      r_l->wait(200ms);
      r_l->take(8, [&](const buckrl_msg_LearnerStats& s, const transport::SampleMeta& m) {
        if (m.valid) last_ = s;
      });
      r_a->take(64, [&](const buckrl_msg_ActorStats& s, const transport::SampleMeta& m) {
        if (!m.valid) return;
        actor_return_[s.actor_id] = s.mean_return;
      });
      if (!o_.quiet) display_.update(progress());
    }
    display_.finish();
  }

  void check_actors() {
    int left = 0;
    for (int i = 0; i < o_.num_actors; ++i) {
      ActorProcess& a = actors_[i];
      int st = 0;
      if (a.pid > 0 && waitpid(a.pid, &st, WNOHANG) == a.pid) {
        if (WIFEXITED(st) && WEXITSTATUS(st) == 0) {  // done, not dead: no restart
          a.pid = -1;
          a.finished = true;
        } else if (a.restarts < kMaxRestarts) {
          ++a.restarts;
          const pid_t old = a.pid;
          a.pid = start_actor(i, true);
          display_.note(fmt::format(
              "buckrl train: actor {} (pid {}) ended with {}; restarted as pid {} ({} of {} "
              "restarts)",
              i, old, exit_text(st), a.pid, a.restarts, kMaxRestarts));
        } else {
          display_.note(fmt::format(
              "buckrl train: actor {} (pid {}) ended with {} after {} restarts; not restarting it",
              i, a.pid, exit_text(st), kMaxRestarts));
          a.pid = -1;
        }
      }
      left += a.pid > 0 || a.finished;
    }
    if (left == 0 && !no_actor_left_) {
      no_actor_left_ = true;
      display_.note(
          "buckrl train: every actor is gone and none can be restarted (see the actor-*.log "
          "files); ending the run");
    }
  }

  Progress progress() const {
    Progress p;
    p.done = last_.inserted;
    p.total = c_.train.total_env_steps;
    p.in_per_s = last_.inserts_per_s;
    p.updates = last_.updates;
    p.updates_per_s = last_.updates_per_s;
    p.loss = last_.loss;
    p.mean_q = last_.mean_q;
    for (auto& [id, v] : actor_return_) p.mean_return += v / actor_return_.size();
    p.actors_alive = static_cast<int>(last_.actors_alive);
    p.actors = o_.num_actors;
    p.dropped = last_.dropped;
    p.rejected = last_.rejected;
    p.elapsed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
    return p;
  }

  int finish() {
    if (!WIFEXITED(learner_status_) || WEXITSTATUS(learner_status_) != 0) {
      fmt::print(stderr, "buckrl train: the learner failed with {} (see {}/learner.log)\n",
                 exit_text(learner_status_), o_.run_dir);
      return 1;
    }
    const std::string best = (fs::path(o_.run_dir) / "best.ckpt").string();
    fmt::print("trained: {} transitions, {} updates; best checkpoint {}\n", last_.inserted,
               last_.updates, best);
    if (o_.evaluate) {
      const std::string dir = (fs::path(o_.run_dir) / "eval").string();
      fmt::print("{}",
                 train::evaluate_against_pi(best, train::paper_scenarios(), dir).short_text(dir));
    }
    return no_actor_left_ ? 1 : 0;
  }

  const LaunchOptions& o_;
  const config::RunConfig& c_;
  const std::string bin_;
  std::vector<ActorProcess> actors_;
  pid_t learner_ = -1;
  int learner_status_ = 0;
  bool stopping_ = false, no_actor_left_ = false;
  buckrl_msg_LearnerStats last_{};
  const std::chrono::steady_clock::time_point t0_ = std::chrono::steady_clock::now();
  ProgressDisplay display_{stderr};
  std::map<int, double> actor_return_;
};

}  // namespace

int launch_training(const LaunchOptions& o) {
  // Refuse a bad config here, before any process starts.
  const config::RunConfig c = config::load_run_config(o.service.config, o.service.sets);
  if (Status e = transport::validate_run_id(o.service.run_id); !e.ok())
    throw config::ConfigError("--run-id: " + e.message());
  if (o.num_actors < 1 || o.num_actors > 64)
    throw config::ConfigError("--actors must be in [1, 64]");
  if (o.actor_priority != "idle" && o.actor_priority != "low" && o.actor_priority != "normal")
    throw config::ConfigError("--actor-priority must be idle, low or normal, not \"" +
                              o.actor_priority + "\"");
  for (const auto& role : security::security_roles()) {
    transport::NetworkConfig net = o.service.net;
    net.security_role = role;
    security::require_keystore(net);  // every role it starts, before anything starts
  }
  fs::create_directories(o.run_dir);
  return Launch(o, c).run();
}

}  // namespace buckrl::tools
