#include "sim/integrator.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace buckrl::sim {

void PrintTo(IntegratorKind k, std::ostream* os) { *os << to_string(k); }

namespace {

class EachIntegrator : public ::testing::TestWithParam<IntegratorKind> {};

TEST_P(EachIntegrator, AveragedSteadyStateIsDutyTimesVinOnResistiveLoad) {
  IntegratorOptions o;
  o.rk4_substeps = 2;
  auto integ = make_integrator(GetParam(), o);
  PlantParams p;
  p.load_resistance_ohm = 10.0;
  const double duty = 0.4;
  PlantState x;
  for (int k = 0; k < 4000; ++k) {  // 0.2 s, many LC damping time constants (2RC = 3 ms)
    ASSERT_TRUE(integ->advance(p, {duty, 200.0, 0.0}, 50e-6, x).ok());
  }
  EXPECT_NEAR(x.vc_v, duty * 200.0, 1e-6);
  EXPECT_NEAR(x.il_a, duty * 200.0 / 10.0, 1e-7);
}

// A stable open-loop run (R load outweighs the CPL's negative incremental conductance) of PWM
// segments with a varying duty, integrated by `kind`; returns the state at every period end.
std::vector<PlantState> pwm_run(IntegratorKind kind, Topology topology, double r_ohm) {
  IntegratorOptions o;
  o.rtol = kind == IntegratorKind::kCvode ? 1e-10 : 1e-9;
  auto integ = make_integrator(kind, o);
  PlantParams p;
  p.load_resistance_ohm = r_ohm;
  p.topology = topology;
  PlantState x;
  std::vector<PlantState> out;
  const double T = p.period_s();
  for (int k = 0; k < 400; ++k) {
    const double d = 0.45 + 0.1 * std::sin(2 * M_PI * k / 100.0);
    const SegmentInput on{1.0, 200.0, 100.0}, off{0.0, 200.0, 100.0};
    EXPECT_TRUE(integ->advance(p, on, d * T, x).ok());
    EXPECT_TRUE(integ->advance(p, off, (1 - d) * T, x).ok());
    out.push_back(x);
  }
  return out;
}

double max_vo_diff(const std::vector<PlantState>& a, const std::vector<PlantState>& b) {
  double m = 0;
  for (size_t i = 0; i < a.size(); ++i) m = std::max(m, std::abs(a[i].vc_v - b[i].vc_v));
  return m;
}

TEST_P(EachIntegrator, AgreesWithCvodeOnSwitchedSegments) {
  const auto ref = pwm_run(IntegratorKind::kCvode, Topology::kSynchronous, 20.0);
  const auto got = pwm_run(GetParam(), Topology::kSynchronous, 20.0);
  // RK4 with 2 steps per segment: about 3 ppm of 100 V after 400 periods.
  const double tol = GetParam() == IntegratorKind::kRk4 ? 5e-4 : 1e-5;
  EXPECT_LT(max_vo_diff(ref, got), tol);
  EXPECT_GT(ref.back().vc_v, 50.0);  // the run did something
}

TEST_P(EachIntegrator, DiodeCurrentStopsAtZeroInDiscontinuousConduction) {
  auto integ = make_integrator(GetParam(), {});
  PlantParams p;
  p.topology = Topology::kDiode;
  p.load_resistance_ohm = 1000.0;
  PlantState x{1.0, 100.0, false};
  // Off interval: iL falls at about Vo/L = 5e4 A/s, reaching 0 after about 20 us of 50 us.
  ASSERT_TRUE(integ->advance(p, {0.0, 200.0, 0.0}, 50e-6, x).ok());
  EXPECT_TRUE(x.dcm);
  EXPECT_EQ(x.il_a, 0.0);
  // Charge delivered before the stop: about 0.5 * 1 A * 20 us = 10 uC, i.e. +0.067 V.
  EXPECT_GT(x.vc_v, 100.0);
  EXPECT_LT(x.vc_v, 100.1);
  // The on interval ends DCM: the current rises again.
  ASSERT_TRUE(integ->advance(p, {1.0, 200.0, 0.0}, 10e-6, x).ok());
  EXPECT_FALSE(x.dcm);
  EXPECT_NEAR(x.il_a, 100.0 / 2e-3 * 10e-6, 0.01);
}

TEST_P(EachIntegrator, DiodeRunAgreesWithCvode) {
  const auto ref = pwm_run(IntegratorKind::kCvode, Topology::kDiode, 200.0);
  const auto got = pwm_run(GetParam(), Topology::kDiode, 200.0);
  const double tol = GetParam() == IntegratorKind::kRk4 ? 2e-2 : 1e-4;
  EXPECT_LT(max_vo_diff(ref, got), tol);
}

INSTANTIATE_TEST_SUITE_P(All, EachIntegrator,
                         ::testing::Values(IntegratorKind::kCvode, IntegratorKind::kErk,
                                           IntegratorKind::kRk4),
                         [](const auto& info) { return std::string(to_string(info.param)); });

TEST(IntegratorKind, ParsesNames) {
  IntegratorKind k;
  EXPECT_TRUE(parse_integrator_kind("erk", k));
  EXPECT_EQ(k, IntegratorKind::kErk);
  EXPECT_FALSE(parse_integrator_kind("euler", k));
}

}  // namespace
}  // namespace buckrl::sim
