// Simulator throughput: control periods simulated per second per core, every integrator and
// fidelity, one env and batched; and the CVODE reference run of a paper scenario. A summary
// after the table gives ratios against the targets and against scalar RK4, measured in
// the same run.
#include <benchmark/benchmark.h>
#include <fmt/format.h>

#include <vector>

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
// `integrator` at its default steps per interval (rk4 2, taylor5 1: more accurate than rk4's 2).
void run_batched(benchmark::State& state, int n, sim::Fidelity f, bool effects,
                 sim::BatchedIntegrator integrator = sim::BatchedIntegrator::kRk4,
                 sim::BatchedBuck::Loops loops = sim::BatchedBuck::kDefaultLoops) {
  const bool rk4 = integrator == sim::BatchedIntegrator::kRk4;
  sim::BatchedBuck b(n, f, rk4 ? 2 : 1, integrator, loops);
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
  state.SetLabel(fmt::format("batched/{}/{}{}{}", sim::to_string(integrator), sim::to_string(f),
                             effects ? "/parasitics" : "",
                             !rk4                                       ? ""
                             : loops == sim::BatchedBuck::Loops::kFused ? "/fused"
                                                                        : "/eigen"));
}

void BM_Batched(benchmark::State& state) {
  run_batched(state, static_cast<int>(state.range(0)), static_cast<sim::Fidelity>(state.range(1)),
              false, static_cast<sim::BatchedIntegrator>(state.range(2)));
}
BENCHMARK(BM_Batched)
    ->ArgNames({"envs", "fidelity", "integrator"})
    ->ArgsProduct({{1, 64, 256, 4096}, {0, 1}, {0, 1}});

void BM_BatchedParasitics(benchmark::State& state) {
  run_batched(state, 4096, static_cast<sim::Fidelity>(state.range(0)), true,
              static_cast<sim::BatchedIntegrator>(state.range(1)));
}
BENCHMARK(BM_BatchedParasitics)
    ->ArgNames({"fidelity", "integrator"})
    ->ArgsProduct({{0, 1}, {0, 1}});

// Both loop forms of the kernel in one run: which one BatchedBuck::kDefaultLoops should be.
void BM_BatchedLoops(benchmark::State& state) {
  run_batched(state, static_cast<int>(state.range(0)), sim::Fidelity::kSwitched, false,
              sim::BatchedIntegrator::kRk4, static_cast<sim::BatchedBuck::Loops>(state.range(1)));
}
BENCHMARK(BM_BatchedLoops)->ArgNames({"envs", "loops"})->ArgsProduct({{16, 64, 4096}, {0, 1}});

// The comparison kernel: the same switched model (R load, CPL with its Vmin resistor, DCR) as
// a plain structure-of-arrays RK4 written by hand, two steps per interval, one loop over the
// lanes per step, left to the compiler to vectorize. BatchedBuck should stay well ahead of it
// built the same way; its taylor5 is more accurate at one step per interval (sim_test's
// BatchedFidelity.IsMoreAccurateThanTwoRk4StepsPerInterval).
struct HandLanes {
  std::vector<double> il, vc, vin, p, inv_l, inv_c, inv_r, r_l, vmin, d;
};

inline void hand_rhs(const HandLanes& x, std::size_t i, double il, double vc, double drive,
                     double& dil, double& dvc) {
  const double icpl =
      vc >= x.vmin[i] ? x.p[i] / vc : (vc > 0.0 ? vc : 0.0) * x.p[i] / (x.vmin[i] * x.vmin[i]);
  dil = (drive - vc - x.r_l[i] * il) * x.inv_l[i];
  dvc = (il - vc * x.inv_r[i] - icpl) * x.inv_c[i];
}

void hand_interval(HandLanes& x, bool on, double period_s, int substeps) {
  const std::size_t n = x.il.size();
  for (int s = 0; s < substeps; ++s)
    for (std::size_t i = 0; i < n; ++i) {
      const double h = (on ? x.d[i] : 1.0 - x.d[i]) * period_s / substeps;
      const double drive = on ? x.vin[i] : 0.0;
      double k1i, k1v, k2i, k2v, k3i, k3v, k4i, k4v;
      hand_rhs(x, i, x.il[i], x.vc[i], drive, k1i, k1v);
      hand_rhs(x, i, x.il[i] + 0.5 * h * k1i, x.vc[i] + 0.5 * h * k1v, drive, k2i, k2v);
      hand_rhs(x, i, x.il[i] + 0.5 * h * k2i, x.vc[i] + 0.5 * h * k2v, drive, k3i, k3v);
      hand_rhs(x, i, x.il[i] + h * k3i, x.vc[i] + h * k3v, drive, k4i, k4v);
      x.il[i] += h / 6.0 * (k1i + 2.0 * k2i + 2.0 * k3i + k4i);
      x.vc[i] += h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
    }
}

void BM_HandSoaRk4(benchmark::State& state) {
  const std::size_t n = 4096;
  const sim::PlantParams p = bench_plant();
  HandLanes x{std::vector<double>(n, 8.0),
              std::vector<double>(n, 100.0),
              std::vector<double>(n, p.vin_v),
              std::vector<double>(n, 300.0),
              std::vector<double>(n),
              std::vector<double>(n, 1.0 / p.capacitance_f),
              std::vector<double>(n, 1.0 / p.load_resistance_ohm),
              std::vector<double>(n, p.inductor_resistance_ohm),
              std::vector<double>(n, p.cpl_vmin_v),
              std::vector<double>(n, 0.5)};
  for (std::size_t i = 0; i < n; ++i)
    x.inv_l[i] = 1.0 / (p.inductance_h * (1.0 + 0.2 * static_cast<double>(i % 5) / 5.0));
  long k = 0;
  for (auto _ : state) {
    for (double& d : x.d) d = 0.5 + 0.01 * ((k & 7) - 3.5) / 3.5;
    hand_interval(x, true, p.period_s(), 2);
    hand_interval(x, false, p.period_s(), 2);
    benchmark::ClobberMemory();
    ++k;
  }
  state.SetItemsProcessed(k * static_cast<long>(n));
  state.SetLabel("hand SoA RK4, 4096 lanes");
}
BENCHMARK(BM_HandSoaRk4);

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
