// A stranger on the domain, for the security tests: a participant of its own (with some
// role's credentials, or none) that tries to create a writer on each named buckrl topic and,
// where it may, publishes forged samples there for a while (weights with version 1e9, learner
// stats that would throttle actors to nothing). Prints one line per topic:
// "TOPIC: refused" or "TOPIC: wrote N samples"; exit 0 either way.
#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <map>
#include <thread>
#include <vector>

#include "buckrl.h"
#include "sim/plant_sampler.hpp"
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

// The run's MDP as its learner publishes it (the actor role may read the weights topic).
struct RunShape {
  std::uint64_t mdp = 0;
  int obs_dim = 0, num_actions = 0;
  bool known = false;
};

// An insider with an actor's credentials: reads the run's shape off the weights topic and every
// auto-indexed actor's id and incarnation off the assignment topic (both readable by the actor
// role), then writes in-bounds batches under each from sequence 500000 on for `seconds`.
void assigned_batches(transport::Participant& pp, transport::Topics& t, const std::string& run,
                      double seconds) {
  auto rw = transport::make_reader(pp, t.weights, run);
  auto ra = transport::make_reader(pp, t.assignments, run);
  auto w = transport::make_writer(pp, t.batches, run);
  RunShape shape;
  std::map<std::int32_t, std::uint64_t> actors;  // index -> incarnation
  std::uint64_t seq = 500'000;
  int n = 0;
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (std::chrono::steady_clock::now() < end) {
    rw->take(1, [&](const buckrl_msg_Weights& m, const transport::SampleMeta& meta) {
      if (meta.valid) shape = {m.arch.mdp, m.arch.obs_dim, m.arch.num_actions, true};
    });
    ra->take(16, [&](const buckrl_msg_Assignment& a, const transport::SampleMeta& meta) {
      if (meta.valid) actors[a.actor_index] = a.incarnation;
    });
    if (shape.known) {
      wire::BatchBuilder b(shape.obs_dim, 8);
      const std::uint16_t plant = b.add_plant(sim::PlantDraw{});
      const std::vector<float> obs(shape.obs_dim, 0.0f);
      for (int i = 0; i < 8; ++i)
        b.add({obs, i % shape.num_actions, 0.0f, 0.9f, obs}, 1.0f, false, false, plant);
      for (const auto& [index, incarnation] : actors) {
        buckrl_msg_TransitionBatch msg{};
        b.view(msg, index, incarnation, run, shape.mdp, seq, 0);
        n += w.write(msg).ok() ? 1 : 0;
      }
      ++seq;
    }
    std::this_thread::sleep_for(20ms);
  }
  fmt::print("{}: wrote {} batches under {} actors' incarnations\n", t.batches.name(), n,
             actors.size());
}

// The real learner's weights, valid in every field, republished from this participant under
// the epoch 2^64 - 1 and version 1e9 for `seconds`: what an unsecured domain lets anyone do.
void copied_weights(transport::Participant& pp, transport::Topics& t, const std::string& run,
                    double seconds) {
  auto r = transport::make_reader(pp, t.weights, run);
  auto w = transport::make_writer(pp, t.weights, run);
  buckrl_msg_Weights msg{};
  std::vector<float> online, target;
  std::vector<std::int32_t> hidden;
  bool have = false;
  int n = 0;
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (std::chrono::steady_clock::now() < end) {
    r->take(1, [&](const buckrl_msg_Weights& m, const transport::SampleMeta& meta) {
      if (!meta.valid || have) return;
      msg = m;
      online.assign(m.online._buffer, m.online._buffer + m.online._length);
      target.assign(m.target._buffer, m.target._buffer + m.target._length);
      hidden.assign(m.arch.hidden._buffer, m.arch.hidden._buffer + m.arch.hidden._length);
      have = true;
    });
    if (have) {
      auto point = [](auto& seq, auto& v) {
        seq._buffer = v.data();
        seq._length = seq._maximum = static_cast<std::uint32_t>(v.size());
        seq._release = false;
      };
      point(msg.online, online);
      point(msg.target, target);
      point(msg.arch.hidden, hidden);
      msg.learner_epoch = ~0ULL;
      msg.version = 1'000'000'000;
      n += w.write(msg).ok() ? 1 : 0;
    }
    std::this_thread::sleep_for(20ms);
  }
  fmt::print("{}: wrote {} copies of the learner's weights\n", t.weights.name(), n);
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
  app.add_option("topics", topics,
                 "weights, learner_stats, transitions, replay_transitions, assigned_batches, "
                 "copied_weights")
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
    else if (name == "assigned_batches")
      assigned_batches(pp, t, run, seconds);
    else if (name == "copied_weights")
      copied_weights(pp, t, run, seconds);
    else if (name == "transitions")
      attempt(pp, t.batches, run, seconds, [&](buckrl_msg_TransitionBatch& m) {
        wire::copy_string(m.run_id, sizeof m.run_id, run);
        m.actor_id = 900;
      });
  }
  return 0;
}
