#include "sim/simulator.hpp"

#include <gtest/gtest.h>

#include <algorithm>

namespace buckrl::sim {
namespace {

struct Extremes {
  double il_min = 1e9, il_max = -1e9, vo_mean = 0;
  bool saw_dcm = false;
};

// Runs `periods` at constant duty, observing the last `tail` periods.
Extremes run_constant(const PlantParams& p, double load_w, double duty, int periods, int tail,
                      Fidelity f = Fidelity::kSwitched,
                      IntegratorKind kind = IntegratorKind::kCvode, PlantState x = {}) {
  SimulatorOptions o;
  o.fidelity = f;
  o.integrator = kind;
  o.observe_per_segment = 8;
  Simulator sim(p, StepSchedule(load_w), {}, o);
  Extremes e;
  long n = 0;
  Observer obs = [&](double, const PlantState& s, const SegmentInput&) {
    e.il_min = std::min(e.il_min, s.il_a);
    e.il_max = std::max(e.il_max, s.il_a);
    e.vo_mean += s.vo_v;
    e.saw_dcm |= s.dcm;
    ++n;
  };
  for (int k = 0; k < periods; ++k) {
    double t = k * sim.period_s();
    EXPECT_TRUE(sim.step_period(duty, t, x, k >= periods - tail ? &obs : nullptr).ok());
  }
  e.vo_mean /= std::max<long>(n, 1);
  return e;
}

TEST(Simulator, SwitchedRippleMatchesTheCcmFormula) {
  PlantParams p;
  p.load_resistance_ohm = 10.0;
  const double D = 0.5;
  const Extremes e = run_constant(p, 0.0, D, 2000, 4);
  const double vo = D * p.vin_v;
  const double expected = (p.vin_v - vo) * D / (p.inductance_h * p.switching_frequency_hz);
  EXPECT_NEAR(e.il_max - e.il_min, expected, 0.02 * expected);  // 1.25 A
  EXPECT_NEAR(e.vo_mean, vo, 0.5);
}

TEST(Simulator, DiodeBuckEntersDcmAtLightLoadAndSynchronousDoesNot) {
  PlantParams p;
  p.load_resistance_ohm = 1000.0;  // 10 W at 100 V, far below the ~62 W CCM boundary
  p.topology = Topology::kDiode;
  // Start at the CCM steady state: this lightly damped LC (2RC = 0.3 s) rings for long from rest.
  const PlantState start{0.1, 100.0, false};
  const Extremes diode =
      run_constant(p, 0.0, 0.5, 2000, 4, Fidelity::kSwitched, IntegratorKind::kCvode, start);
  EXPECT_TRUE(diode.saw_dcm);
  EXPECT_EQ(diode.il_min, 0.0);
  EXPECT_GT(diode.vo_mean, 110.0);  // DCM lifts the output above D Vin
  p.topology = Topology::kSynchronous;
  const Extremes sync =
      run_constant(p, 0.0, 0.5, 2000, 4, Fidelity::kSwitched, IntegratorKind::kCvode, start);
  EXPECT_FALSE(sync.saw_dcm);
  EXPECT_LT(sync.il_min, 0.0);
  EXPECT_NEAR(sync.vo_mean, 100.0, 0.5);
}

TEST(Simulator, SplitsThePeriodAtALoadStepInsideIt) {
  // A step half-way into the on interval must give the same state as integrating the pieces.
  PlantParams p;
  SimulatorOptions o;
  Simulator sim(p, StepSchedule({{0.0, 300.0}, {10e-6, 900.0}}), {}, o);
  PlantState x{3.0, 100.0, false};
  double t = 0.0;
  ASSERT_TRUE(sim.step_period(0.5, t, x, nullptr).ok());
  EXPECT_DOUBLE_EQ(t, 50e-6);

  auto integ = make_integrator(IntegratorKind::kCvode, {});
  PlantState y{3.0, 100.0, false};
  ASSERT_TRUE(integ->advance(p, {1.0, 200.0, 300.0}, 10e-6, y).ok());
  ASSERT_TRUE(integ->advance(p, {1.0, 200.0, 900.0}, 15e-6, y).ok());
  ASSERT_TRUE(integ->advance(p, {0.0, 200.0, 900.0}, 25e-6, y).ok());
  EXPECT_NEAR(x.vo_v, y.vo_v, 1e-9);
  EXPECT_NEAR(x.il_a, y.il_a, 1e-9);
}

TEST(Simulator, AveragedAndSwitchedAgreeOnTheMean) {
  PlantParams p;
  p.load_resistance_ohm = 10.0;
  const Extremes sw = run_constant(p, 0.0, 0.45, 2000, 20);
  const Extremes av = run_constant(p, 0.0, 0.45, 2000, 20, Fidelity::kAveraged);
  EXPECT_NEAR(sw.vo_mean, av.vo_mean, 0.05);
}

}  // namespace
}  // namespace buckrl::sim
