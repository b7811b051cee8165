// buckrl-bench-scale: many actors across hosts. H network-namespace hosts joined by a bridge (a
// switch namespace), the learner alone on host 0, N actors spread round-robin over the others,
// real buckrl-learner and buckrl-actor processes. For each actor count it prints: the CPU an
// idle actor costs (actors up, no learner yet: discovery and heartbeats only), the discovery
// time from the learner's start until every actor's batches arrive, the learner's ingest and
// update rates over a steady window once the replay is full (and the update rate against the
// 1-actor run of the same pass), the bytes the learner's host sends per second and per weights
// publication, dropped and rejected batches, and the CPU (cores) the learner and all actors used
// over the window. Passes: multicast (one weights packet per publication reaches every host) and
// unicast (--peers: one copy per matched reader).
//
//   buckrl-bench-scale [--hosts 3] [--actors 1,4,16,64] [--window 10] [--mode both]
// Needs root (ip netns); run it on an otherwise idle machine.
#include <fcntl.h>
#include <fmt/format.h>
#include <sched.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "buckrl.h"
#include "process/process.hpp"
#include "transport/topics.hpp"

namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using namespace buckrl;
using Clock = std::chrono::steady_clock;

int sh(const std::string& cmd) { return std::system((cmd + " >/dev/null 2>&1").c_str()); }

/// H hosts (namespaces brh<i>-TAG, address 10.214.77.<i+1>, interface v<i>h) on one bridge.
class Hosts {
 public:
  explicit Hosts(int n) : n_(n), tag_(std::to_string(::getpid() % 100000)) {
    const std::string sw = switch_ns();
    ok_ = sh(fmt::format("ip netns add {0} && ip -n {0} link add br0 type bridge && ip -n {0} "
                         "link set br0 type bridge mcast_snooping 0 && ip -n {0} link set br0 up",
                         sw)) == 0;
    for (int i = 0; ok_ && i < n; ++i)
      ok_ =
          sh(fmt::format("ip netns add {0} && ip -n {0} link set lo up && ip link add v{1}h netns "
                         "{0} type veth peer name v{1}s{2} netns {3} && ip -n {3} link set "
                         "v{1}s{2} master br0 up && ip -n {0} addr add 10.214.77.{4}/24 dev "
                         "v{1}h && ip -n {0} link set v{1}h up",
                         ns(i), i, tag_, sw, i + 1)) == 0;
  }
  ~Hosts() {
    for (int i = 0; i < n_; ++i) sh("ip netns del " + ns(i));
    sh("ip netns del " + switch_ns());
  }
  bool ok() const { return ok_; }
  std::string ns(int i) const { return fmt::format("brh{}-{}", i, tag_); }
  std::string iface(int i) const { return fmt::format("v{}h", i); }
  std::string address(int i) const { return fmt::format("10.214.77.{}", i + 1); }
  std::string all_addresses() const {
    std::string s;
    for (int i = 0; i < n_; ++i) s += (i ? "," : "") + address(i);
    return s;
  }
  /// Moves this process (its thread, before any other exists) into host `i`'s namespace.
  bool enter(int i) const {
    const int fd = ::open(("/var/run/netns/" + ns(i)).c_str(), O_RDONLY);
    const bool entered = fd >= 0 && ::setns(fd, CLONE_NEWNET) == 0;
    if (fd >= 0) ::close(fd);
    return entered;
  }

 private:
  std::string switch_ns() const { return "brs-" + tag_; }
  int n_;
  std::string tag_;
  bool ok_ = false;
};

pid_t spawn(const std::vector<std::string>& args, const fs::path& log) {
  try {
    return process::spawn_logged(args, log.string(), false);
  } catch (const std::exception& e) {
    fmt::print(stderr, "buckrl-bench-scale: {}\n", e.what());
    return -1;
  }
}

void stop_all(const std::vector<pid_t>& pids) {
  for (pid_t p : pids)
    if (p > 0) kill(p, SIGTERM);
  const auto end = Clock::now() + 20s;
  for (pid_t p : pids) {
    while (p > 0 && waitpid(p, nullptr, WNOHANG) == 0 && Clock::now() < end)
      std::this_thread::sleep_for(20ms);
    if (p > 0 && waitpid(p, nullptr, WNOHANG) == 0) {
      kill(p, SIGKILL);
      waitpid(p, nullptr, 0);
    }
  }
}

/// CPU seconds (user + system) a process has used.
double cpu_s(pid_t pid) {
  std::ifstream f(fmt::format("/proc/{}/stat", pid));
  std::string line;
  if (!std::getline(f, line)) return 0.0;
  std::istringstream rest(line.substr(line.rfind(')') + 2));
  std::string field;
  unsigned long long utime = 0, stime = 0;
  for (int i = 3; i <= 15 && rest >> field; ++i) {
    if (i == 14) utime = std::stoull(field);
    if (i == 15) stime = std::stoull(field);
  }
  return static_cast<double>(utime + stime) / static_cast<double>(::sysconf(_SC_CLK_TCK));
}

double total_cpu_s(const std::vector<pid_t>& pids) {
  double s = 0;
  for (pid_t p : pids) s += cpu_s(p);
  return s;
}

/// Bytes sent by interface `iface` in the namespace of process `pid`.
unsigned long long tx_bytes(pid_t pid, const std::string& iface) {
  std::ifstream f(fmt::format("/proc/{}/net/dev", pid));
  for (std::string line; std::getline(f, line);) {
    const auto colon = line.find(':');
    if (colon == std::string::npos) continue;
    std::string name = line.substr(0, colon);
    name.erase(0, name.find_first_not_of(' '));
    if (name != iface) continue;
    std::istringstream in(line.substr(colon + 1));
    unsigned long long v = 0, tx = 0;
    for (int i = 0; i < 9 && in >> v; ++i)
      if (i == 8) tx = v;
    return tx;
  }
  return 0;
}

struct Row {
  int actors = 0;
  double idle_cpu_pct = 0, discovery_s = -1, ingest = 0, updates = 0, egress_mb_s = 0;
  double egress_kb_per_version = 0;
  double actors_cores = 0, learner_cores = 0;  ///< CPU used over the window
  unsigned long long dropped = 0, rejected = 0;
  unsigned sending = 0;
};

struct Options {
  int hosts = 3;
  std::vector<int> actors{1, 4, 16, 64};
  double window_s = 10.0;
  std::string mode = "both";
  int publish_every = 0;           ///< the learner's --publish-every (0 = its default)
  double publish_interval_s = -1;  ///< the learner's --publish-interval (< 0 = its default)
  /// The window starts once the learner holds this many transitions: sum-tree sampling slows as
  /// the replay fills (cache misses), so every count is measured with the replay full.
  std::uint64_t fill = 1'000'000;
  std::string bin;
  fs::path logs = "runs/bench-scale";
};

Row measure(const Options& o, const Hosts& h, bool multicast, int n, int domain) {
  Row r;
  r.actors = n;
  const std::string run = fmt::format("scale-{}-{}", multicast ? "mc" : "uc", n);
  const fs::path dir = o.logs / run;
  fs::remove_all(dir);
  fs::create_directories(dir);
  auto net_args = [&](int host) {
    std::vector<std::string> a{"--domain", std::to_string(domain), "--interface", h.iface(host)};
    if (multicast)
      a.push_back("--multicast");
    else
      a.insert(a.end(), {"--peers", h.all_addresses()});
    return a;
  };
  std::vector<pid_t> actors;
  for (int i = 0; i < n; ++i) {
    const int host = 1 + i % (o.hosts - 1);
    std::vector<std::string> a{"/usr/sbin/ip",
                               "netns",
                               "exec",
                               h.ns(host),
                               o.bin + "/buckrl-actor",
                               "--run-id",
                               run,
                               "--actor-index",
                               std::to_string(i),
                               "--num-actors",
                               std::to_string(n),
                               "--learner-timeout",
                               "180",
                               "-q"};
    for (auto& x : net_args(host)) a.push_back(x);
    actors.push_back(spawn(a, dir / fmt::format("actor-{}.log", i)));
  }
  // Idle: the actors are up and discover each other, no learner yet.
  std::this_thread::sleep_for(std::chrono::seconds(3 + n / 8));
  const double c0 = total_cpu_s(actors);
  const auto t_idle = Clock::now();
  std::this_thread::sleep_for(4s);
  r.idle_cpu_pct = 100.0 * (total_cpu_s(actors) - c0) /
                   std::chrono::duration<double>(Clock::now() - t_idle).count() / n;

  transport::NetworkConfig net;
  net.interface = h.iface(0);
  net.multicast = multicast;
  if (!multicast) net.peers = {h.address(0)};
  for (int i = 1; !multicast && i < o.hosts; ++i) net.peers.push_back(h.address(i));
  transport::Participant pp(domain, net, "buckrl-bench-scale");
  transport::Topic<buckrl_msg_LearnerStats> tl(pp);
  auto rl = transport::make_reader(pp, tl, run);
  buckrl_msg_LearnerStats last{};
  auto poll = [&](std::chrono::milliseconds wait) {
    rl->wait(wait);
    rl->take(8, [&](const buckrl_msg_LearnerStats& s, const transport::SampleMeta& m) {
      if (m.valid) last = s;
    });
  };
  std::vector<std::string> l{"/usr/sbin/ip",
                             "netns",
                             "exec",
                             h.ns(0),
                             o.bin + "/buckrl-learner",
                             "--run-id",
                             run,
                             "--run-dir",
                             (dir / "learner").string(),
                             "--eval-every",
                             "0",
                             "--max-transitions",
                             "1000000000",
                             "--time-limit",
                             "600",
                             "--set",
                             "train.min_replay=2000",
                             "--set",
                             "train.checkpoint_every_updates=100000000",
                             "-q"};
  for (auto& x : net_args(0)) l.push_back(x);
  if (o.publish_every > 0) l.insert(l.end(), {"--publish-every", std::to_string(o.publish_every)});
  if (o.publish_interval_s >= 0)
    l.insert(l.end(), {"--publish-interval", fmt::format("{}", o.publish_interval_s)});
  const auto t_learner = Clock::now();
  const pid_t learner = spawn(l, dir / "learner.log");
  while (last.actors_sending < static_cast<unsigned>(n) && Clock::now() - t_learner < 180s)
    poll(100ms);
  if (last.actors_sending >= static_cast<unsigned>(n))
    r.discovery_s = std::chrono::duration<double>(Clock::now() - t_learner).count();
  // Let the rate settle with the replay full, then the window.
  while (last.replay_size < o.fill && Clock::now() - t_learner < 300s) poll(100ms);
  const auto settle = Clock::now() + 3s;
  while (Clock::now() < settle) poll(100ms);
  const buckrl_msg_LearnerStats a = last;
  const unsigned long long tx0 = tx_bytes(learner, h.iface(0));
  const double actors_cpu0 = total_cpu_s(actors), learner_cpu0 = cpu_s(learner);
  const auto t0 = Clock::now();
  while (Clock::now() - t0 < std::chrono::duration<double>(o.window_s)) poll(100ms);
  const double dt = std::chrono::duration<double>(Clock::now() - t0).count();
  const buckrl_msg_LearnerStats b = last;
  const double tx = static_cast<double>(tx_bytes(learner, h.iface(0)) - tx0);
  r.actors_cores = (total_cpu_s(actors) - actors_cpu0) / dt;
  r.learner_cores = (cpu_s(learner) - learner_cpu0) / dt;
  r.ingest = (b.inserted - a.inserted) / dt;
  r.updates = (b.updates - a.updates) / dt;
  r.egress_mb_s = tx / dt / 1e6;
  if (b.weights_version > a.weights_version)
    r.egress_kb_per_version = tx / 1e3 / static_cast<double>(b.weights_version - a.weights_version);
  r.dropped = b.dropped;
  r.rejected = b.rejected;
  r.sending = b.actors_sending;
  std::vector<pid_t> all = actors;
  all.push_back(learner);
  stop_all(all);
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  CLI::App app{"buckrl-bench-scale: actors across network-namespace hosts"};
  app.add_option("--hosts", o.hosts, "hosts: the learner's and H-1 for the actors")
      ->capture_default_str()
      ->check(CLI::Range(2, 16));
  app.add_option("--actors", o.actors, "actor counts to measure")
      ->delimiter(',')
      ->check(CLI::Range(1, 256));
  app.add_option("--window", o.window_s, "seconds of steady state measured per count")
      ->capture_default_str()
      ->check(CLI::Range(2.0, 600.0));
  app.add_option("--mode", o.mode, "multicast, unicast or both")
      ->capture_default_str()
      ->check(CLI::IsMember({"multicast", "unicast", "both"}));
  app.add_option("--publish-interval", o.publish_interval_s,
                 "the learner publishes weights at most once per this many seconds (default: its "
                 "own)");
  app.add_option("--publish-every", o.publish_every,
                 "the learner publishes weights every K updates (default: its own)")
      ->check(CLI::Range(1, 1000000));
  app.add_option("--fill", o.fill,
                 "the window starts once the replay holds this many transitions (its capacity)")
      ->capture_default_str();
  app.add_option("--logs", o.logs, "where the processes' logs go")->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  if (::geteuid() != 0) {
    fmt::print(stderr, "buckrl-bench-scale: needs root (ip netns)\n");
    return 2;
  }
  o.bin = fs::read_symlink("/proc/self/exe").parent_path().string();
  Hosts hosts(o.hosts);
  if (!hosts.ok()) {
    fmt::print(stderr, "buckrl-bench-scale: cannot create network namespaces and a bridge\n");
    return 1;
  }
  if (!hosts.enter(0)) {
    fmt::print(stderr, "buckrl-bench-scale: cannot enter the learner's namespace\n");
    return 1;
  }
  fmt::print(
      "{} hosts on one bridge: the learner on {}, actors round-robin on the other {}; "
      "{} s windows\n",
      o.hosts, hosts.address(0), o.hosts - 1, o.window_s);
  int domain = 60;
  for (const bool multicast : {true, false}) {
    if (o.mode != "both" && (o.mode == "multicast") != multicast) continue;
    fmt::print("\n{}:\n", multicast ? "multicast (--multicast)" : "unicast (--peers)");
    fmt::print("{:>6} {:>12} {:>10} {:>12} {:>10} {:>6} {:>10} {:>12} {:>8} {:>8} {:>7} {:>8}\n",
               "actors", "idle CPU/act", "discovery", "ingest/s", "updates/s", "vs 1", "egress",
               "per weights", "dropped", "rejected", "learner", "actors");
    double base_updates = 0;
    for (int n : o.actors) {
      const Row r = measure(o, hosts, multicast, n, domain++);
      if (base_updates == 0) base_updates = r.updates;
      fmt::print(
          "{:>6} {:>11.2f}% {:>9.1f}s {:>12.0f} {:>10.0f} {:>5.2f}x {:>6.2f}MB/s {:>10.1f}kB {:>8} "
          "{:>8} {:>7.2f} {:>8.2f}{}\n",
          r.actors, r.idle_cpu_pct, r.discovery_s, r.ingest, r.updates,
          base_updates > 0 ? r.updates / base_updates : 0.0, r.egress_mb_s, r.egress_kb_per_version,
          r.dropped, r.rejected, r.learner_cores, r.actors_cores,
          r.discovery_s < 0 ? fmt::format("  (only {} of {} actors sent)", r.sending, n) : "");
      std::fflush(stdout);
    }
  }
  return 0;
}
