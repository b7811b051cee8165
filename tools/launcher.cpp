#include "tools/launcher.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <filesystem>
#include <map>
#include <thread>

#include "buckrl.h"
#include "config/run_config.hpp"
#include "config/toml_reader.hpp"
#include "train/trainer.hpp"
#include "transport/topics.hpp"

extern char** environ;

namespace buckrl::tools {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

std::string executable_dir() {
  std::error_code ec;
  const fs::path self = fs::read_symlink("/proc/self/exe", ec);
  return ec ? std::string(".") : self.parent_path().string();
}

namespace {

pid_t spawn(const std::vector<std::string>& args, const std::string& log) {
  std::vector<char*> argv;
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, STDOUT_FILENO, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC,
                                   0644);
  posix_spawn_file_actions_adddup2(&fa, STDOUT_FILENO, STDERR_FILENO);
  pid_t pid = 0;
  const int rc = posix_spawn(&pid, argv[0], &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  if (rc != 0)
    throw std::runtime_error(fmt::format("cannot start {}: {}", args[0], std::strerror(rc)));
  return pid;
}

std::vector<std::string> service_args(const service::ServiceOptions& s) {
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
  return a;
}

}  // namespace

int launch_training(const LaunchOptions& o) {
  // Refuse a bad config here, before any process starts.
  const config::RunConfig c = config::load_run_config(o.service.config, o.service.sets);
  if (auto e = transport::validate_run_id(o.service.run_id); !e.empty())
    throw config::ConfigError("--run-id: " + e);
  if (o.num_actors < 1 || o.num_actors > 64)
    throw config::ConfigError("--actors must be in [1, 64]");
  fs::create_directories(o.run_dir);
  const std::string bin = executable_dir();
  std::vector<std::string> largs{bin + "/buckrl-learner", "--run-dir", o.run_dir};
  for (auto& a : service_args(o.service)) largs.push_back(a);
  if (o.time_limit_s > 0)
    largs.insert(largs.end(), {"--time-limit", fmt::format("{}", o.time_limit_s)});
  const pid_t learner = spawn(largs, (fs::path(o.run_dir) / "learner.log").string());
  std::vector<pid_t> actors;
  for (int i = 0; i < o.num_actors; ++i) {
    std::vector<std::string> aargs{bin + "/buckrl-actor", "--actor-index", std::to_string(i),
                                   "--num-actors", std::to_string(o.num_actors)};
    for (auto& a : service_args(o.service)) aargs.push_back(a);
    actors.push_back(spawn(aargs, (fs::path(o.run_dir) / fmt::format("actor-{}.log", i)).string()));
  }
  fmt::print(stderr,
             "buckrl train: run {} in {}: learner pid {}, {} actors (logs in the run folder)\n",
             o.service.run_id, o.run_dir, learner, o.num_actors);

  // One progress display from the run's statistics topics.
  transport::Participant pp(o.service.domain, o.service.net, "buckrl-train");
  transport::Topic<buckrl_msg_LearnerStats> t_l(pp);
  transport::Topic<buckrl_msg_ActorStats> t_a(pp);
  auto r_l = transport::make_reader(pp, t_l, o.service.run_id);
  auto r_a = transport::make_reader(pp, t_a, o.service.run_id);
  buckrl_msg_LearnerStats last{};
  std::map<int, double> actor_sps, actor_return;
  bool forwarded = false;
  int learner_status = 0;
  auto last_print = std::chrono::steady_clock::now();
  for (;;) {
    if (service::stop_flag().load() && !forwarded) {
      fmt::print(stderr, "buckrl train: stopping (final checkpoint follows)\n");
      kill(learner, SIGTERM);
      forwarded = true;
    }
    const pid_t done = waitpid(learner, &learner_status, WNOHANG);
    if (done == learner) break;
    r_l->wait(200ms);
    r_l->take(8, [&](const buckrl_msg_LearnerStats& s, const transport::SampleMeta& m) {
      if (m.valid) last = s;
    });
    r_a->take(64, [&](const buckrl_msg_ActorStats& s, const transport::SampleMeta& m) {
      if (!m.valid) return;
      actor_sps[s.actor_id] = s.env_steps_per_s;
      actor_return[s.actor_id] = s.mean_return;
    });
    if (!o.quiet && std::chrono::steady_clock::now() - last_print > 2s) {
      double sps = 0, ret = 0;
      for (auto& [id, v] : actor_sps) sps += v;
      for (auto& [id, v] : actor_return) ret += v / actor_return.size();
      fmt::print(stderr,
                 "transitions {:>9} / {}  {:>7.0f}/s in  updates {:>7} ({:>5.0f}/s)  loss {:8.3g}  "
                 "Q {:7.3f}  "
                 "return {:8.2f}  actors {}/{} ({:.0f} steps/s)  dropped {}  rejected {}\n",
                 last.inserted, c.train.total_env_steps, last.inserts_per_s, last.updates,
                 last.updates_per_s, last.loss, last.mean_q, ret, last.actors_alive, o.num_actors,
                 sps, last.dropped, last.rejected);
      last_print = std::chrono::steady_clock::now();
    }
  }
  for (pid_t a : actors) kill(a, SIGTERM);
  for (pid_t a : actors) {
    int st = 0;
    waitpid(a, &st, 0);
  }
  if (!WIFEXITED(learner_status) || WEXITSTATUS(learner_status) != 0) {
    fmt::print(stderr, "buckrl train: the learner failed (see {}/learner.log)\n", o.run_dir);
    return 1;
  }
  const std::string best = (fs::path(o.run_dir) / "best.ckpt").string();
  fmt::print("trained: {} transitions, {} updates; best checkpoint {}\n", last.inserted,
             last.updates, best);
  if (o.evaluate)
    fmt::print("{}", train::evaluate_against_pi(best, train::paper_scenarios(),
                                                (fs::path(o.run_dir) / "eval").string()));
  return 0;
}

}  // namespace buckrl::tools
