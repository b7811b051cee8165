// Simulator throughput: control periods simulated per second per core, every integrator and
// fidelity, one env and batched; and the CVODE reference run of a paper scenario. A summary
// after the table gives ratios against the targets and against scalar RK4, measured in
// the same run.
#include <benchmark/benchmark.h>
#include <fmt/format.h>

#include "control/pi.hpp"
#include "eval/runner.hpp"
#include "eval/scenario.hpp"
#include "sim/batched.hpp"
#include "sim/simulator.hpp"

namespace {

using namespace buckrl;

// A stable operating point: 20 ohm (0.05 S) outweighs the CPL's -P/V^2 = -0.03 S.
sim::PlantParams bench_plant() {
  sim::PlantParams p;
  p.load_resistance_ohm = 20.0;
  return p;
}

void BM_Scalar(benchmark::State& state) {
  sim::SimulatorOptions o;
  o.integrator = static_cast<sim::IntegratorKind>(state.range(0));
  o.fidelity = static_cast<sim::Fidelity>(state.range(1));
  o.integrator_options.rtol = 1e-6;  // a training-grade tolerance, not the reference's 1e-10
  sim::Simulator s(bench_plant(), sim::StepSchedule(300.0), {}, o);
  sim::PlantState x{8.0, 100.0, false};
  long k = 0;
  for (auto _ : state) {
    double t = k * s.period_s();
    const double d = 0.5 + 0.02 * ((k & 7) - 3.5) / 3.5;
    if (!s.step_period(d, t, x, nullptr).ok()) state.SkipWithError("integrator failed");
    ++k;
  }
  benchmark::DoNotOptimize(x);
  state.SetItemsProcessed(k);
  state.SetLabel(fmt::format("{}/{}", sim::to_string(o.integrator), sim::to_string(o.fidelity)));
}
BENCHMARK(BM_Scalar)->ArgNames({"integrator", "fidelity"})->ArgsProduct({{0, 1, 2}, {0, 1}});

// `effects`: the MCU scenarios' power stage (DCR, Ron, dead time and body diode, ESR) in
// every lane, against none.
void run_batched(benchmark::State& state, int n, sim::Fidelity f, bool effects) {
  sim::BatchedBuck b(n, f, 2);
  for (int i = 0; i < n; ++i) {
    sim::PlantParams p = bench_plant();
    p.inductance_h *= 1.0 + 0.2 * (i % 5) / 5.0;
    if (effects) {
      p.inductor_resistance_ohm = 0.05;
      p.switch_resistance_ohm = 0.05;
      p.dead_time_s = 200e-9;
      p.body_diode_drop_v = 1.0;
      p.capacitor_esr_ohm = 0.1;
    }
    b.set_plant(i, p);
    b.set_load_w(i, 300.0);
    b.set_state(i, 8.0, 100.0);
  }
  Eigen::ArrayXd duty = Eigen::ArrayXd::Constant(n, 0.5);
  long k = 0;
  for (auto _ : state) {
    duty = 0.5 + 0.01 * ((k & 7) - 3.5) / 3.5 + 0.0 * duty;
    b.step(duty);
    benchmark::ClobberMemory();
    ++k;
  }
  state.SetItemsProcessed(k * n);
  state.SetLabel(fmt::format("batched/{}{}", sim::to_string(f), effects ? "/parasitics" : ""));
}

void BM_Batched(benchmark::State& state) {
  run_batched(state, static_cast<int>(state.range(0)), static_cast<sim::Fidelity>(state.range(1)),
              false);
}
BENCHMARK(BM_Batched)->ArgNames({"envs", "fidelity"})->ArgsProduct({{1, 64, 256, 4096}, {0, 1}});

void BM_BatchedParasitics(benchmark::State& state) {
  run_batched(state, 4096, static_cast<sim::Fidelity>(state.range(0)), true);
}
BENCHMARK(BM_BatchedParasitics)->ArgNames({"fidelity"})->Arg(0)->Arg(1);

void BM_CvodePaper900w(benchmark::State& state) {
  const eval::Scenario s = eval::load_scenario("paper-900w");
  sim::SimulatorOptions o;  // switched, CVODE at rtol 1e-10
  o.observe_per_segment = 1;
  for (auto _ : state) {
    control::DoubleLoopPi pi(s.pi);
    const eval::RunResult r = eval::run_scenario(s, pi, o);
    if (r.status != eval::RunStatus::kOk) state.SkipWithError("run failed");
    benchmark::DoNotOptimize(r.trace.data());
  }
  state.SetLabel("paper-900w, 0.2 s, switched, CVODE rtol 1e-10");
}
BENCHMARK(BM_CvodePaper900w)->Unit(benchmark::kMillisecond)->Iterations(3);

}  // namespace
