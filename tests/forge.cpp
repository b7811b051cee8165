// A stranger on the domain, for the security tests: a participant of its own (with some
// role's credentials, or none) that tries to create a writer on each named buckrl topic and,
// where it may, publishes forged samples there for a while (weights with version 1e9, learner
// stats that would throttle actors to nothing). Prints one line per topic:
// "TOPIC: refused" or "TOPIC: wrote N samples"; exit 0 either way.
#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <thread>

#include "buckrl.h"
#include "transport/topics.hpp"
#include "wire/wire.hpp"

using namespace buckrl;
using namespace std::chrono_literals;

namespace {

template <class T, class Fill>
void attempt(transport::Participant& pp, transport::Topic<T>& topic, const std::string& run,
             double seconds, Fill&& fill) {
  try {
    auto w = transport::make_writer(pp, topic, run);
    T msg{};
    fill(msg);
    int n = 0;
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    while (std::chrono::steady_clock::now() < end) {
      n += w.write(msg).ok() ? 1 : 0;
      std::this_thread::sleep_for(20ms);
    }
    fmt::print("{}: wrote {} samples\n", topic.name(), n);
  } catch (const transport::DdsError& e) {
    fmt::print("{}: refused ({})\n", topic.name(), e.what());
  }
}

// Copies of a real actor's batches (read off the transitions topic: an unsecured domain lets
// anyone) under its id and incarnation, sequence + 500000 (the insider's attack on the
// learner's bookkeeping), written from this participant for `seconds`.
void replay_transitions(transport::Participant& pp, transport::Topics& t, const std::string& run,
                        double seconds) {
  auto r = transport::make_reader(pp, t.batches, run);
  auto w = transport::make_writer(pp, t.batches, run);
  int n = 0;
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (std::chrono::steady_clock::now() < end) {
    r->wait(50ms);
    std::vector<wire::OwnedBatch> copies;
    r->take(16, [&](const buckrl_msg_TransitionBatch& b, const transport::SampleMeta& m) {
      // Not its own copies (which it reads back too): those carry the jumped sequence.
      if (m.valid && b.seq < 500'000) copies.push_back(wire::copy_batch(b));
    });
    for (wire::OwnedBatch& c : copies) {
      c.msg.seq += 500'000;
      n += w.write(c.msg).ok() ? 1 : 0;
    }
  }
  fmt::print("{}: replayed {} batches\n", t.batches.name(), n);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"buckrl-forge: a stranger's participant (security tests)"};
  transport::NetworkConfig net;
  std::string run = "default";
  std::vector<std::string> topics;
  double seconds = 2.0;
  app.add_option("--security", net.security_dir, "keystore");
  app.add_option("--role", net.security_role, "credentials of this role");
  app.add_option("--run-id", run);
  app.add_option("--seconds", seconds);
  app.add_option("topics", topics, "weights, learner_stats, transitions, replay_transitions")
      ->required();
  CLI11_PARSE(app, argc, argv);
  transport::Participant pp(0, net, "buckrl-forge");
  transport::Topics t(pp);
  for (const auto& name : topics) {
    if (name == "weights")
      attempt(pp, t.weights, run, seconds, [&](buckrl_msg_Weights& m) {
        wire::copy_string(m.run_id, sizeof m.run_id, run);
        m.learner_epoch = ~0ULL;
        m.version = 1'000'000'000;
      });
    else if (name == "learner_stats")
      attempt(pp, t.learner_stats, run, seconds, [&](buckrl_msg_LearnerStats& m) {
        wire::copy_string(m.run_id, sizeof m.run_id, run);
        m.updates_per_s = 1.0;  // would throttle every actor to a crawl
        m.owed_updates = m.max_owed_updates = 1.0;
      });
    else if (name == "replay_transitions")
      replay_transitions(pp, t, run, seconds);
    else if (name == "transitions")
      attempt(pp, t.batches, run, seconds, [&](buckrl_msg_TransitionBatch& m) {
        wire::copy_string(m.run_id, sizeof m.run_id, run);
        m.actor_id = 900;
      });
  }
  return 0;
}
