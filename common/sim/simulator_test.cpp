#include "sim/simulator.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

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
    e.vo_mean += s.vc_v;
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
  EXPECT_NEAR(x.vc_v, y.vc_v, 1e-9);
  EXPECT_NEAR(x.il_a, y.il_a, 1e-9);
}

TEST(Simulator, AveragedAndSwitchedAgreeOnTheMean) {
  PlantParams p;
  p.load_resistance_ohm = 10.0;
  const Extremes sw = run_constant(p, 0.0, 0.45, 2000, 20);
  const Extremes av = run_constant(p, 0.0, 0.45, 2000, 20, Fidelity::kAveraged);
  EXPECT_NEAR(sw.vo_mean, av.vo_mean, 0.05);
}

// Mean capacitor voltage at period starts over the last `tail` of `periods` at a fixed duty.
double boundary_mean_vc(const PlantParams& p, double duty, Fidelity f, int periods = 4000,
                        int tail = 400) {
  SimulatorOptions o;
  o.fidelity = f;
  Simulator sim(p, StepSchedule(0.0), {}, o);
  PlantState x{100.0 / 20.0, 100.0};
  double sum = 0.0;
  for (int k = 0; k < periods; ++k) {
    double t = k * sim.period_s();
    EXPECT_TRUE(sim.step_period(duty, t, x, nullptr).ok());
    if (k >= periods - tail) sum += x.vc_v;
  }
  return sum / tail;
}

class Parasitics : public ::testing::TestWithParam<Fidelity> {};

// Dead time after each edge with iL > 0: the node sits at -Vf instead of Vin for td after the
// rising edge and instead of 0 after the falling one: Vin td f + 2 td f Vf volt-seconds lost.
TEST_P(Parasitics, DeadTimeLosesItsVoltSecondsAtEachEdge) {
  PlantParams p;
  p.load_resistance_ohm = 20.0;  // 5 A: iL > 0 all period, the low-side diode carries it
  const double ideal = boundary_mean_vc(p, 0.5, GetParam());
  p.dead_time_s = 500e-9;
  p.body_diode_drop_v = 1.0;
  const double dead = boundary_mean_vc(p, 0.5, GetParam());
  const double tdf = p.dead_time_s * p.switching_frequency_hz;
  const double expected = -(p.vin_v * tdf + 2.0 * tdf * p.body_diode_drop_v);  // -2.02 V
  EXPECT_NEAR(dead - ideal, expected, 0.02 * std::abs(expected));
}

// A conducting switch all period (high side on, then low side) adds Ron to the DCR: the
// output divides d Vin by R / (R + Ron).
TEST_P(Parasitics, SwitchResistanceDividesTheOutputWithTheLoad) {
  PlantParams p;
  p.load_resistance_ohm = 20.0;
  p.switch_resistance_ohm = 0.5;
  const double vo = boundary_mean_vc(p, 0.5, GetParam());
  EXPECT_NEAR(vo, 100.0 * 20.0 / 20.5, 0.02);
}

INSTANTIATE_TEST_SUITE_P(Both, Parasitics,
                         ::testing::Values(Fidelity::kSwitched, Fidelity::kAveraged),
                         [](const auto& info) { return std::string(to_string(info.param)); });

// The output across C and ESR moves at once by ESR x the change of the capacitor current.
TEST(Simulator, TheOutputStepsByEsrTimesTheLoadCurrentStep) {
  PlantParams p;
  p.capacitor_esr_ohm = 0.05;
  const PlantState x{3.0, 100.0};
  const double before = output_voltage(p, x, 300.0), after = output_voltage(p, x, 900.0);
  EXPECT_NEAR(before - after, 0.05 * (900.0 - 300.0) / 100.0, 1e-12);
  EXPECT_DOUBLE_EQ(before, 100.0);  // 3 A in, 3 A to the CPL: no capacitor current
  p.capacitor_esr_ohm = 0.0;
  EXPECT_EQ(output_voltage(p, x, 900.0), x.vc_v);
}

TEST(Simulator, DeadTimeAndItsDiodeAreRefusedWhereTheyCannotBe) {
  PlantParams p;
  p.dead_time_s = 1e-6;
  EXPECT_TRUE(validate(p).ok());
  p.topology = Topology::kDiode;
  EXPECT_NE(validate(p).message().find("dead_time_s"), std::string::npos);
  p.topology = Topology::kSynchronous;
  p.dead_time_s = 10e-6;  // a fifth of the 50 us period
  EXPECT_NE(validate(p).message().find("dead_time_s"), std::string::npos);
  p.dead_time_s = 0.0;
  p.capacitor_esr_ohm = -1.0;
  EXPECT_NE(validate(p).message().find("capacitor_esr_ohm"), std::string::npos);
}

}  // namespace
}  // namespace buckrl::sim
