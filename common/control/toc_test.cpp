#include "control/toc.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace buckrl::control {
namespace {

// The ellipses against a fine explicit integration of L diL/dt = node - vo, C dvo/dt = iL - io.
TEST(Toc, TheNaturalTrajectoriesAreTheLosslessModelsSolution) {
  const TocConfig c;
  for (bool on : {true, false}) {
    StatePoint x{5.0, 90.0};
    const int n = 100000;
    const double h = 200e-6 / n, node = on ? 200.0 : 0.0;
    for (int k = 0; k < n; ++k) {  // midpoint steps
      const double il = x.il_a + 0.5 * h * (node - x.vo_v) / c.inductance_h;
      const double vo = x.vo_v + 0.5 * h * (x.il_a - 9.0) / c.capacitance_f;
      x = {x.il_a + h * (node - vo) / c.inductance_h, x.vo_v + h * (il - 9.0) / c.capacitance_f};
    }
    const StatePoint y = natural_trajectory(c, {5.0, 90.0}, on, 200e-6, 9.0, 200.0);
    EXPECT_NEAR(y.il_a, x.il_a, 1e-6) << on;
    EXPECT_NEAR(y.vo_v, x.vo_v, 1e-6) << on;
  }
}

// g is zero at the target, negative where the state lacks energy and positive where it has
// too much; coasting off from a point of g = 0 with iL above the target peaks exactly at Vref.
TEST(Toc, TheSwitchingSurfaceSeparatesTooLittleFromTooMuchEnergy) {
  const TocConfig c;
  const double it = 9.0;
  EXPECT_NEAR(switching_surface_v(c, {it, 100.0}, it, 200.0), 0.0, 1e-12);
  EXPECT_LT(switching_surface_v(c, {it, 95.0}, it, 200.0), 0.0);
  EXPECT_GT(switching_surface_v(c, {it + 3.0, 100.0}, it, 200.0), 0.0);
  EXPECT_GT(switching_surface_v(c, {it - 3.0, 104.0}, it, 200.0), 0.0);
  // On the surface with iL = 15 A: vo^2 = Vref^2 - (L / C) 36.
  const double vo = std::sqrt(100.0 * 100.0 - c.inductance_h / c.capacitance_f * 36.0);
  StatePoint x{15.0, vo};
  EXPECT_NEAR(switching_surface_v(c, x, it, 200.0), 0.0, 1e-9);
  double peak = 0.0;
  for (int k = 0; k < 400; ++k) {
    x = natural_trajectory(c, x, false, 1e-6, it, 200.0);
    peak = std::max(peak, x.vo_v);
  }
  EXPECT_NEAR(peak, 100.0, 1e-3);
}

Measurement sample(double vo, double il) { return {0.0, vo, il, 200.0}; }

// Steady at 900 W, then the state the first sample after a load step sees: full on, the
// period's peak current within the limit, then the duty falls as the state nears the surface.
TEST(Toc, ALoadStepGetsFullOnWithinTheCurrentLimit) {
  TocConfig c;
  TimeOptimalController toc(c);
  toc.reset();
  for (int k = 0; k < 50; ++k) toc.update(sample(100.0, 3.0 - 0.3));  // 300 W: 3 A, valley
  EXPECT_NEAR(toc.target_current_a(), 3.0, 0.2);
  // The load jumped to 900 W: vo falls 2 V in a period with iL unchanged.
  EXPECT_EQ(toc.update(sample(98.0, 2.7)), 1.0);
  EXPECT_GT(toc.target_current_a(), 8.0);
  EXPECT_FALSE(toc.pi_active());
  // Near the limit the duty keeps the period's peak at 20 A.
  const double d = toc.update(sample(95.0, 19.5));
  EXPECT_LT(d, 1.0);
  const double peak =
      natural_trajectory(c, {19.5, 95.0}, true, d * c.sample_period_s, 900.0 / 95.0, 200.0).il_a;
  EXPECT_NEAR(peak, 20.0, 0.01);  // its load estimate, not 900 W / 95 V exactly
}

// A toc that only observes a loop another controller runs keeps the load estimate that the
// acting toc builds from the same samples and duties, and, engaged, takes over on the surface.
TEST(Toc, ObservingAnotherControllersLoopKeepsTheLoadEstimate) {
  TocConfig c;
  c.delay_periods = 1;  // the duty that fed the plant is the one before last
  TimeOptimalController acting(c), watching(c);
  acting.reset();
  watching.reset();
  for (int k = 0; k < 60; ++k) {
    const double p_w = k < 30 ? 300.0 : 900.0;  // a load step half-way through
    const Measurement m{k * 50e-6, 100.0 - 0.05 * (k % 7), p_w / 100.0 - 0.3, 200.0};
    watching.observe(m, acting.update(m));
    ASSERT_DOUBLE_EQ(watching.target_current_a(), acting.target_current_a()) << "period " << k;
  }
  EXPECT_GT(watching.target_current_a(), 8.0);
  // An observer that had been handed over to its PI goes back to the surface when engaged.
  watching.engage();
  EXPECT_FALSE(watching.pi_active());
  EXPECT_EQ(watching.update(sample(96.0, 5.0)), 1.0);  // 4 V low, far below the load: full on
}

TEST(Toc, BadSettingsAreRefusedNamingTheField) {
  auto why = [](auto&& spoil) {
    TocConfig c;
    spoil(c);
    return validate(c).message();
  };
  EXPECT_NE(why([](TocConfig& c) { c.inductance_h = 0.0; }).find("inductance_h"),
            std::string::npos);
  EXPECT_NE(why([](TocConfig& c) { c.delay_periods = 2; }).find("delay_periods"),
            std::string::npos);
  EXPECT_NE(why([](TocConfig& c) { c.load_gain = 0.0; }).find("load_gain"), std::string::npos);
  EXPECT_NE(why([](TocConfig& c) { c.takeover_v = 0.05; }).find("takeover_v"), std::string::npos);
  EXPECT_NE(why([](TocConfig& c) { c.pi.kvp = -1.0; }).find("pi"), std::string::npos);
  EXPECT_NE(why([](TocConfig& c) { c.landing_margin_v = c.takeover_v; }).find("landing_margin_v"),
            std::string::npos);
  EXPECT_NE(why([](TocConfig& c) { c.startup_margin_v = -0.1; }).find("startup_margin_v"),
            std::string::npos);
  TocConfig negative_vref;
  negative_vref.vref_v = -1.0;
  EXPECT_THROW(TimeOptimalController{negative_vref}, std::invalid_argument);
}

}  // namespace
}  // namespace buckrl::control
