// Learning-core throughput: DQN updates at batch 256 for the paper critic and the 64-64 MLP,
// the paper critic's all-action scoring against a naive per-action state-path pass, and
// replay insert / sample / priority-update rates at capacity 1e6.
#include <benchmark/benchmark.h>
#include <fmt/format.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>

#include "rl/checkpoint.hpp"
#include "rl/critic.hpp"
#include "rl/dqn.hpp"
#include "rl/mdp.hpp"
#include "rl/replay.hpp"

namespace {

using namespace buckrl;

// A benchmark whose setup or step fails measures nothing: stop with the message.
void must(const Status& s, const char* what) {
  if (s.ok()) return;
  fmt::print(stderr, "buckrl-bench: {}: {}\n", what, s.message());
  std::exit(1);
}

rl::PrioritizedReplay& full_replay() {
  static rl::PrioritizedReplay* r = [] {
    rl::ReplayConfig c;
    c.capacity = 1'000'000;
    auto* rep = new rl::PrioritizedReplay(c, 6, 1);
    std::mt19937_64 rng(2);
    std::uniform_real_distribution<float> u(-1, 1);
    std::vector<float> o(6), x(6);
    for (std::size_t i = 0; i < c.capacity; ++i) {
      for (int k = 0; k < 6; ++k) o[k] = u(rng), x[k] = u(rng);
      must(rep->insert({o, static_cast<std::int32_t>(i % 12), u(rng), 0.9f, x}, std::abs(u(rng))),
           "replay fill");
    }
    return rep;
  }();
  return *r;
}

rl::Architecture arch_of(int kind, int actions) {
  if (kind == 0) return {rl::CriticKind::kPaper, 6, actions, actions == 12 ? 1 : 2, {4, 8}};
  return {rl::CriticKind::kMlp, 6, actions, 1, {64, 64}};
}

void BM_DqnUpdate(benchmark::State& state) {
  const int kind = static_cast<int>(state.range(0));
  const rl::ActionSpace space(state.range(1) == 12 ? rl::ActionConfig::authors_duties()
                                                   : rl::ActionConfig::paper_carrier());
  rl::Dqn dqn(rl::DqnConfig{}, rl::make_critic(arch_of(kind, space.size()), space.features(), 1));
  rl::PrioritizedReplay& r = full_replay();
  rl::Batch b;
  must(r.sample(256, 0.5, b), "replay sample");
  for (auto& a : b.action) a %= space.size();
  rl::Vector td;
  for (auto _ : state) {
    const rl::UpdateStats s = dqn.update(b, td);
    benchmark::DoNotOptimize(s.loss);
  }
  state.SetItemsProcessed(state.iterations());
  state.SetLabel(fmt::format("{} critic, {} actions, batch 256, Double DQN",
                             kind == 0 ? "paper 4-8-8" : "MLP 64-64", space.size()));
}
BENCHMARK(BM_DqnUpdate)
    ->ArgNames({"critic", "actions"})
    ->Args({0, 18})
    ->Args({0, 12})
    ->Args({1, 12})
    ->Args({1, 18});

// Scoring all actions of a batch: the shared state path versus one full pass per action.
void BM_PaperScoreAll(benchmark::State& state) {
  const bool naive = state.range(0) == 1;
  const rl::ActionSpace space(rl::ActionConfig::paper_carrier());
  auto critic = rl::make_critic(arch_of(0, space.size()), space.features(), 1);
  const rl::Matrix obs = rl::Matrix::Random(6, 256);
  rl::Matrix q;
  rl::Vector qa;
  rl::IndexVector acts(256);
  for (auto _ : state) {
    if (naive) {
      for (int a = 0; a < space.size(); ++a) {
        acts.setConstant(a);
        critic->q_taken(obs, acts, qa);  // recomputes the state path for every action
        benchmark::DoNotOptimize(qa.data());
      }
    } else {
      critic->q_all(obs, q);
      benchmark::DoNotOptimize(q.data());
    }
  }
  state.SetLabel(naive ? "per-action passes" : "shared state path");
}
BENCHMARK(BM_PaperScoreAll)->ArgName("naive")->Arg(0)->Arg(1);

void BM_ReplaySample(benchmark::State& state) {
  rl::PrioritizedReplay& r = full_replay();
  rl::Batch b;
  for (auto _ : state) {
    must(r.sample(256, 0.5, b), "replay sample");
    benchmark::DoNotOptimize(b.obs.data());
  }
  state.SetItemsProcessed(state.iterations() * 256);
  state.SetLabel("batch 256 from a full 1e6 replay");
}
BENCHMARK(BM_ReplaySample);

// The same draw without the sum tree (uniform replay): what the rows and weights alone cost.
void BM_ReplaySampleUniform(benchmark::State& state) {
  static rl::PrioritizedReplay* r = [] {
    rl::ReplayConfig c;
    c.capacity = 1'000'000;
    c.prioritized = false;
    auto* rep = new rl::PrioritizedReplay(c, 6, 1);
    std::vector<float> o(6, 0.1f), x(6, 0.2f);
    for (std::size_t i = 0; i < c.capacity; ++i)
      must(rep->insert({o, static_cast<std::int32_t>(i % 12), 0.5f, 0.9f, x}), "replay fill");
    return rep;
  }();
  rl::Batch b;
  for (auto _ : state) {
    must(r->sample(256, 0.5, b), "replay sample");
    benchmark::DoNotOptimize(b.obs.data());
  }
  state.SetItemsProcessed(state.iterations() * 256);
  state.SetLabel("uniform, batch 256 from 1e6");
}
BENCHMARK(BM_ReplaySampleUniform);

void BM_ReplayUpdatePriorities(benchmark::State& state) {
  rl::PrioritizedReplay& r = full_replay();
  rl::Batch b;
  must(r.sample(256, 0.5, b), "replay sample");
  std::vector<float> p(256, 0.3f);
  for (auto _ : state) must(r.update_priorities(b.index, p), "priority update");
  state.SetItemsProcessed(state.iterations() * 256);
}
BENCHMARK(BM_ReplayUpdatePriorities);

void BM_ReplayInsert(benchmark::State& state) {
  rl::PrioritizedReplay& r = full_replay();  // full: every insert evicts
  std::vector<float> o(6, 0.1f), x(6, 0.2f);
  for (auto _ : state) must(r.insert({o, 3, 0.5f, 0.9f, x}), "replay insert");
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_ReplayInsert);

// A learner checkpoint with a full 1e6 replay: what training waits for with
// rl::CheckpointWriter (serializing; the checksum and the file are written in the background)
// against a synchronous rl::save_checkpoint. Their ratio is the stall the background write
// leaves on the training thread.
void BM_CheckpointStall(benchmark::State& state) {
  const bool synchronous = state.range(0) == 1;
  const rl::ActionSpace space(rl::ActionConfig::paper_carrier());
  rl::Dqn dqn(rl::DqnConfig{}, rl::make_critic(arch_of(0, space.size()), space.features(), 1));
  rl::CheckpointMeta meta;
  meta.config_toml = std::string(4000, '#');
  const std::string path = "/tmp/buckrl-bench-" + std::to_string(::getpid()) + ".ckpt";
  rl::CheckpointWriter writer;
  for (auto _ : state) {
    if (synchronous) {
      const auto t0 = std::chrono::steady_clock::now();
      rl::save_checkpoint(path, dqn, meta, &full_replay());
      state.SetIterationTime(
          std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    } else {
      state.SetIterationTime(writer.save(path, dqn, meta, &full_replay()));
      writer.wait();  // not counted: the training thread would be training meanwhile
    }
  }
  std::remove(path.c_str());
}
BENCHMARK(BM_CheckpointStall)
    ->ArgName("synchronous")
    ->Arg(0)
    ->Arg(1)
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond);

}  // namespace
