#include "tools/monitor.hpp"

#include <fmt/format.h>

#include <chrono>
#include <map>
#include <set>

#include "config/toml_reader.hpp"
#include "security/security.hpp"
#include "transport/discovery.hpp"
#include "transport/topics.hpp"
#include "wire/msg_json.hpp"

namespace buckrl::tools {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

namespace {

int topics(const MonitorOptions& o, transport::Participant& pp) {
  const double settle = o.duration_s > 0 ? o.duration_s : 2.0;
  const transport::Discovery d =
      transport::discover(pp, std::chrono::milliseconds(static_cast<long>(settle * 1000)));
  const std::string part = transport::run_partition(o.service.run_id);
  // Participants that have at least one endpoint in the run's partition belong to the run.
  std::set<std::string> in_run;
  for (const auto& e : d.endpoints)
    for (const auto& p : e.partitions)
      if (p == part) in_run.insert(e.participant_guid);
  nlohmann::json j{{"run_id", o.service.run_id},
                   {"domain", o.service.domain},
                   {"participants", nlohmann::json::array()}};
  for (const auto& p : d.participants) {
    if (!in_run.count(p.guid)) continue;
    nlohmann::json pj{{"guid", p.guid},
                      {"host", p.host},
                      {"pid", p.pid},
                      {"process", p.process},
                      {"name", p.name},
                      {"publications", nlohmann::json::array()},
                      {"subscriptions", nlohmann::json::array()}};
    for (const auto& e : d.endpoints) {
      if (e.participant_guid != p.guid) continue;
      nlohmann::json ej{{"topic", e.topic}, {"type", e.type}, {"partitions", e.partitions}};
      pj[e.is_writer ? "publications" : "subscriptions"].push_back(ej);
    }
    j["participants"].push_back(pj);
  }
  if (o.json) {
    fmt::print("{}\n", j.dump(2));
    return 0;
  }
  fmt::print("run {} on domain {}: {} participants\n", o.service.run_id, o.service.domain,
             j["participants"].size());
  for (const auto& p : j["participants"]) {
    fmt::print("  {} on {} pid {} ({})\n", p["name"].get<std::string>(),
               p["host"].get<std::string>(), p["pid"].get<std::string>(),
               p["process"].get<std::string>());
    for (const char* kind : {"publications", "subscriptions"})
      for (const auto& e : p[kind])
        fmt::print("    {} {:<22} {:<32} partition {}\n", kind[0] == 'p' ? "pub" : "sub",
                   e["topic"].get<std::string>(), e["type"].get<std::string>(),
                   e["partitions"].dump());
  }
  return 0;
}

template <class T>
int stream(const MonitorOptions& o, transport::Participant& pp, bool hz) {
  transport::Topic<T> topic(pp);
  auto reader = transport::make_reader(pp, topic, o.service.run_id);
  const auto start = Clock::now();
  auto window = Clock::now();
  long n = 0, total = 0;
  std::size_t bytes = 0;
  while (!process::stop_flag().load()) {
    if (o.duration_s > 0 &&
        std::chrono::duration<double>(Clock::now() - start).count() > o.duration_s)
      break;
    reader->wait(100ms);
    reader->take(64, [&](const T& s, const transport::SampleMeta& m) {
      if (!m.valid) return;
      ++n;
      ++total;
      bytes += wire::wire_bytes(s);
      if (!hz) fmt::print("{}\n", wire::to_json(s, o.full).dump());
    });
    if (!hz) std::fflush(stdout);
    if (!hz && o.count > 0 && total >= o.count) break;
    const double dt = std::chrono::duration<double>(Clock::now() - window).count();
    if (hz && dt >= 1.0) {
      fmt::print("{}: {:.1f} samples/s, {:.2f} MB/s\n", transport::TopicTraits<T>::name, n / dt,
                 bytes / dt / 1e6);
      std::fflush(stdout);
      n = 0;
      bytes = 0;
      window = Clock::now();
    }
  }
  return 0;
}

namespace {

constexpr double kStaleS = 3.0;  // stats are published every second: older ones are marked

double age_s(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

// " [stats 12 s old]" when the last sample is older than kStaleS.
std::string staleness(Clock::time_point heard) {
  const double a = age_s(heard);
  return a > kStaleS ? fmt::format(" [stats {:.0f} s old]", a) : std::string();
}

// The learner's line: finished (its last stats said so), gone (its liveliness was lost), or
// running; rates are marked as the last ones when it no longer runs.
std::string learner_line(const buckrl_msg_LearnerStats& l, bool alive, Clock::time_point heard) {
  const std::string state = l.finished ? fmt::format("finished {:.0f} s ago; last", age_s(heard))
                            : !alive
                                ? fmt::format("GONE (last heard {:.0f} s ago); last", age_s(heard))
                                : std::string("running;");
  return fmt::format(
      "learner {} pid {}: {} updates {} ({:.0f}/s), inserted {} ({:.0f}/s), replay {}, loss "
      "{:.3g}, Q {:.3f}, weights v{}, rejected {}, dropped {}, actors alive {}{}\n",
      l.host, l.pid, state, l.updates, l.updates_per_s, l.inserted, l.inserts_per_s, l.replay_size,
      l.loss, l.mean_q, l.weights_version, l.rejected, l.dropped, l.actors_alive,
      alive && !l.finished ? staleness(heard) : std::string());
}

struct ActorSeen {
  buckrl_msg_ActorStats s{};
  bool alive = true;
  Clock::time_point heard;
};

// An actor that stopped is shown as such ("left" when it said so, "DEAD" when its liveliness
// was lost), its rate marked as its last; a live one's stats older than kStaleS carry their age.
std::string actor_line(int id, const ActorSeen& a) {
  return fmt::format(
      "actor {} {} pid {}: {}  {}{:.0f} steps/s, {} episodes, return {:.2f}, eps {:.3f}, "
      "weights v{} (stale {}), sent {}, failed {}{}\n",
      id, a.s.host, a.s.pid, a.alive ? "alive" : (a.s.leaving ? "left " : "DEAD "),
      a.alive ? "" : "last ", a.s.env_steps_per_s, a.s.episodes, a.s.mean_return, a.s.epsilon,
      a.s.weights_version, a.s.staleness, a.s.batches_sent, a.s.send_failures,
      a.alive ? staleness(a.heard) : std::string());
}

}  // namespace

int stats(const MonitorOptions& o, transport::Participant& pp) {
  transport::Topic<buckrl_msg_LearnerStats> tl(pp);
  transport::Topic<buckrl_msg_ActorStats> ta(pp);
  auto rl = transport::make_reader(pp, tl, o.service.run_id);
  auto ra = transport::make_reader(pp, ta, o.service.run_id);
  buckrl_msg_LearnerStats l{};
  bool have_l = false, l_alive = true;
  Clock::time_point l_heard;
  std::map<int, ActorSeen> actors;
  std::map<std::uint64_t, int> writer_of;  // SampleMeta::writer -> actor id
  const auto start = Clock::now();
  auto last = Clock::now();
  while (!process::stop_flag().load()) {
    if (o.duration_s > 0 && age_s(start) > o.duration_s) break;
    rl->wait(200ms);
    rl->take(8, [&](const buckrl_msg_LearnerStats& s, const transport::SampleMeta& m) {
      if (m.valid) l = s, have_l = true, l_heard = Clock::now();
      l_alive = m.instance_alive;
    });
    ra->take(64, [&](const buckrl_msg_ActorStats& s, const transport::SampleMeta& m) {
      // Every sample carries its instance's state: the last valid one may already be gone.
      if (m.valid) {
        actors[s.actor_id] = {s, !s.leaving, Clock::now()};  // a last sample says it stops
        writer_of[m.writer] = s.actor_id;
      }
      if (!m.instance_alive && writer_of.count(m.writer)) actors[writer_of[m.writer]].alive = false;
    });
    if (Clock::now() - last < 1s) continue;
    last = Clock::now();
    fmt::print("--- run {} ---\n", o.service.run_id);
    if (have_l)
      fmt::print("{}", learner_line(l, l_alive, l_heard));
    else
      fmt::print(
          "learner: not heard yet (none is running for this run id on domain {}; a finished "
          "run's learner has exited, and its stats went with it)\n",
          o.service.domain);
    for (const auto& [id, a] : actors) fmt::print("{}", actor_line(id, a));
    std::fflush(stdout);
  }
  return 0;
}

// A container healthcheck: healthy (0) once the run's learner is heard ingesting transitions
// within the duration; 1 otherwise, saying which.
int health(const MonitorOptions& o, transport::Participant& pp) {
  transport::Topic<buckrl_msg_LearnerStats> tl(pp);
  auto rl = transport::make_reader(pp, tl, o.service.run_id);
  const double within_s = o.duration_s > 0 ? o.duration_s : 10.0;
  const auto start = Clock::now();
  bool heard = false;
  buckrl_msg_LearnerStats l{};
  while (!process::stop_flag().load() &&
         std::chrono::duration<double>(Clock::now() - start).count() < within_s) {
    rl->wait(100ms);
    rl->take(8, [&](const buckrl_msg_LearnerStats& s, const transport::SampleMeta& m) {
      if (m.valid && o.service.run_id == s.run_id) l = s, heard = true;
    });
    if (heard && l.inserted > 0 && (l.inserts_per_s > 0 || l.finished)) {
      fmt::print("healthy: learner {} pid {} ingests {:.0f} transitions/s ({} in, {} updates)\n",
                 l.host, l.pid, l.inserts_per_s, l.inserted, l.updates);
      return 0;
    }
  }
  if (!heard)
    fmt::print("unhealthy: no learner of run {} heard within {:g} s\n", o.service.run_id, within_s);
  else
    fmt::print("unhealthy: learner {} pid {} heard, not ingesting ({} in, actors alive {})\n",
               l.host, l.pid, l.inserted, l.actors_alive);
  return 1;
}

}  // namespace

int run_monitor(const MonitorOptions& o) {
  if (Status e = transport::validate_run_id(o.service.run_id); !e.ok())
    throw config::ConfigError("--run-id: " + e.message());
  transport::NetworkConfig net = o.service.net;
  net.security_role = "monitor";
  security::require_keystore(net);
  transport::Participant pp(o.service.domain, net, "buckrl-monitor");
  if (o.command == "topics") return topics(o, pp);
  if (o.command == "stats") return stats(o, pp);
  if (o.command == "health") return health(o, pp);
  const bool hz = o.command == "hz";
  if (o.command != "echo" && !hz)
    throw config::ConfigError(
        fmt::format("monitor {}: expected topics, echo, hz, stats or health", o.command));
  if (o.topic == "weights") return stream<buckrl_msg_Weights>(o, pp, hz);
  if (o.topic == "transitions") return stream<buckrl_msg_TransitionBatch>(o, pp, hz);
  if (o.topic == "actor_stats") return stream<buckrl_msg_ActorStats>(o, pp, hz);
  if (o.topic == "learner_stats") return stream<buckrl_msg_LearnerStats>(o, pp, hz);
  if (o.topic == "eval") return stream<buckrl_msg_EvalResult>(o, pp, hz);
  if (o.topic == "join") return stream<buckrl_msg_Join>(o, pp, hz);
  if (o.topic == "assignment") return stream<buckrl_msg_Assignment>(o, pp, hz);
  throw config::ConfigError(
      fmt::format("monitor {}: unknown topic \"{}\" (weights, transitions, actor_stats, "
                  "learner_stats, eval, join, assignment)",
                  o.command, o.topic));
}

}  // namespace buckrl::tools
