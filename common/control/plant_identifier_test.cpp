#include "control/plant_identifier.hpp"

#include <gtest/gtest.h>

#include <algorithm>

#include "sim/simulator.hpp"

namespace buckrl::control {
namespace {

// A start-up on the switched plant (CVODE) whose L and C are off the Table I model, under a
// current-limited soft start (full on to 20 A, then a duty holding it), with a CPL below its
// Vmin: the estimates land within 1 % of the plant's L and C before vo reaches the window's
// 45 V, and stay there through the rest of the rise.
void expect_identified(double inductance_h, double capacitance_f) {
  sim::PlantParams p;
  p.inductance_h = inductance_h;
  p.capacitance_f = capacitance_f;
  sim::Simulator s(p, sim::StepSchedule(300.0), sim::StepSchedule(p.vin_v), {});
  PlantIdentifier id;
  sim::PlantState x;
  double t = 0.0;
  Measurement before{t, x.vc_v, x.il_a, p.vin_v};
  bool had_both_by_45v = false;
  for (int k = 0; k < 40; ++k) {
    // Full on below 18 A, else the duty whose period ends near 20 A (valley sampling).
    const double duty = x.il_a < 18.0 ? 1.0 : std::clamp(x.vc_v / p.vin_v + 0.05, 0.0, 1.0);
    ASSERT_TRUE(s.step_period(duty, t, x, nullptr).ok());
    const Measurement after{t, x.vc_v, x.il_a, p.vin_v};
    id.observe(before, after, duty, 0.0, 2e-3);
    before = after;
    if (x.vc_v < 45.0) had_both_by_45v = id.inductance_h() && id.capacitance_f();
  }
  EXPECT_TRUE(had_both_by_45v);
  ASSERT_TRUE(id.inductance_h() && id.capacitance_f());
  EXPECT_NEAR(*id.inductance_h() / inductance_h, 1.0, 0.01);
  EXPECT_NEAR(*id.capacitance_f() / capacitance_f, 1.0, 0.01);
}

TEST(PlantIdentifier, FindsLAndCFromAStartUpOffTheModel) {
  expect_identified(2.4e-3, 120e-6);
  expect_identified(1.6e-3, 180e-6);
  expect_identified(2.0e-3, 150e-6);
}

// Without excitation (steady samples) there is no estimate, and a reset forgets what was seen.
TEST(PlantIdentifier, GivesNoEstimateBeforeTheSamplesExciteIt) {
  PlantIdentifier id;
  const Measurement steady{0.0, 100.0, 3.0, 200.0};
  for (int k = 0; k < 100; ++k) id.observe(steady, steady, 0.5, 0.0, 2e-3);
  EXPECT_FALSE(id.inductance_h());
  EXPECT_FALSE(id.capacitance_f());  // vo above the linear-load window
  // One full-on period: 100 V for 50 us on 2 mH is 2.5 A, but one is not excitation enough.
  id.observe({0.0, 100.0, 3.0, 200.0}, {50e-6, 100.0, 5.5, 200.0}, 1.0, 0.0, 2e-3);
  EXPECT_FALSE(id.inductance_h());
  for (int k = 0; k < 3; ++k)
    id.observe({0.0, 100.0, 3.0, 200.0}, {50e-6, 100.0, 5.5, 200.0}, 1.0, 0.0, 2e-3);
  ASSERT_TRUE(id.inductance_h());
  EXPECT_NEAR(*id.inductance_h(), 2e-3, 1e-12);
  id.reset();
  EXPECT_FALSE(id.inductance_h());
}

}  // namespace
}  // namespace buckrl::control
