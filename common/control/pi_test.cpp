#include "control/pi.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace buckrl::control {
namespace {

TEST(DoubleLoopPi, FirstUpdateMatchesHandComputation) {
  PiConfig c;
  DoubleLoopPi pi(c);
  pi.reset();
  // vo = 99 V, iL = 2 A: ev = 1 V, iref = 0.33 + 40 * 1 * 50e-6 = 0.332 A;
  // ei = -1.668 A, duty = 0.09 * ei + 35 * ei * 50e-6 < 0 -> clamped to 0 with no integration.
  EXPECT_EQ(pi.update({0.0, 99.0, 2.0, 200.0}), 0.0);
  EXPECT_NEAR(pi.current_reference_a(), 0.332, 1e-12);
  pi.reset();
  // vo = 90 V, iL = 0: ev = 10, iref = 3.3 + 0.02 = 3.32 A, duty = 0.09*3.32 + 35*3.32*50e-6.
  EXPECT_NEAR(pi.update({0.0, 90.0, 0.0, 200.0}), 0.09 * 3.32 + 35 * 3.32 * 50e-6, 1e-12);
}

TEST(DoubleLoopPi, AntiWindupKeepsIntegratorsAtTheLimits) {
  PiConfig c;
  DoubleLoopPi pi(c);
  pi.reset();
  // Long saturation: output held at 0 V with no current. Without anti-windup the voltage
  // integrator would reach 40 * 100 * 1 s = 4000 A.
  for (int k = 0; k < 20000; ++k) pi.update({k * 50e-6, 0.0, 0.0, 200.0});
  EXPECT_EQ(pi.current_reference_a(), c.current_max_a);
  // One sample at the reference: the reference must leave the limit at once.
  pi.update({1.0, 100.0, c.current_max_a, 200.0});
  EXPECT_LT(pi.current_reference_a(), c.current_max_a);
  EXPECT_GE(pi.current_reference_a(), c.current_min_a);
}

TEST(DoubleLoopPi, PinnedReferenceRunsTheCurrentLoopAndHandsBackBumplessly) {
  PiConfig c;
  DoubleLoopPi pi(c);
  pi.reset();
  // Pinned far above the clamp: the reference is the 20 A clamp, the duty the current loop's.
  const double d = pi.update_pinned({0.0, 95.0, 12.0, 200.0}, 1e9);
  EXPECT_EQ(pi.current_reference_a(), c.current_max_a);
  EXPECT_NEAR(d, 0.09 * 8.0 + 35 * 8.0 * 50e-6, 1e-12);
  // The voltage loop resumes from the iL sampled at hand-back (15 A after a period at full on),
  // not from the 12 A of the pinned period, nor at the clamp or zero.
  pi.update({50e-6, 95.0, 15.0, 200.0});
  EXPECT_NEAR(pi.current_reference_a(), 15.0 + 40 * 5.0 * 50e-6, 1e-9);
  // Later periods integrate as usual: no second resume.
  pi.update({100e-6, 95.0, 5.0, 200.0});
  EXPECT_NEAR(pi.current_reference_a(), 15.0 + 2 * 40 * 5.0 * 50e-6, 1e-9);
}

// The soft-start's reference, read back through the voltage loop's P part alone (kvi = 0):
// iref = kvp (reference - vo) for as long as iref stays inside the clamp.
TEST(DoubleLoopPi, SoftStartRaisesTheReferenceFromTheFirstSampleAlongAFirstOrderCurve) {
  PiConfig c;
  c.kvi = 0.0;
  c.kvp = 0.1;
  c.soft_start_s = 1e-3;
  DoubleLoopPi pi(c);
  pi.reset();
  const double a = 1.0 - std::exp(-50e-6 / 1e-3);  // one period's step of the filter
  double reference_v = 0.0;                        // the first sample's vo
  for (int k = 0; k < 200; ++k) {
    reference_v += (100.0 - reference_v) * a;
    pi.update({k * 50e-6, 0.0, 0.0, 200.0});  // vo held at 0 V: iref = kvp x reference
    ASSERT_NEAR(pi.current_reference_a(), std::min(0.1 * reference_v, 20.0), 1e-9) << k;
  }
  // A reset starts again from the next first sample (here 60 V).
  pi.reset();
  pi.update({0.0, 60.0, 0.0, 200.0});
  EXPECT_NEAR(pi.current_reference_a(), 0.1 * (40.0 * a), 1e-9);
  // A preset (a hand-over after a controller did the start-up) ends the soft-start: the
  // integral is set for iref 0 A against Vref at 60 V, and 10 V lower adds kvp x 10 V.
  pi.preset({0.0, 60.0, 0.0, 200.0}, 0.0, 0.0);
  pi.update({50e-6, 50.0, 0.0, 200.0});
  EXPECT_NEAR(pi.current_reference_a(), 0.1 * 10.0, 1e-9);
  // Started at or above Vref, the reference is Vref.
  pi.reset();
  pi.update({0.0, 101.0, 0.0, 200.0});
  EXPECT_EQ(pi.current_reference_a(), 0.0);  // -0.1 A clamped at the 0 A limit
}

// preset_ramped: the same integrals as preset against the resumed reference, so the next
// update moves the reference one soft-start step from there (99.88 V toward Vref), not to
// Vref at once; without a soft-start it is preset.
TEST(DoubleLoopPi, ARampedPresetResumesTheSoftStartAtTheGivenReference) {
  PiConfig c;
  c.kvi = 0.0;
  c.kvp = 0.1;
  c.soft_start_s = 1e-3;
  const double a = 1.0 - std::exp(-50e-6 / 1e-3);
  DoubleLoopPi ramped(c), plain(c);
  ramped.reset();
  plain.reset();
  const Measurement m{0.0, 99.88, 5.0, 200.0};
  ramped.preset_ramped(m, 5.0, 0.5, 99.88);
  plain.preset(m, 5.0, 0.5);
  ramped.update({50e-6, 99.88, 5.0, 200.0});
  plain.update({50e-6, 99.88, 5.0, 200.0});
  EXPECT_NEAR(ramped.current_reference_a(), 5.0 + 0.1 * (0.12 * a), 1e-9);
  EXPECT_NEAR(plain.current_reference_a(), 5.0, 1e-9);  // preset on Vref: the same error
  c.soft_start_s = 0.0;
  DoubleLoopPi no_soft_start(c);
  no_soft_start.reset();
  no_soft_start.preset_ramped(m, 5.0, 0.5, 99.88);
  no_soft_start.update({50e-6, 99.88, 5.0, 200.0});
  EXPECT_NEAR(no_soft_start.current_reference_a(), 5.0, 1e-9);
}

TEST(DoubleLoopPi, WithoutSoftStartTheReferenceIsVrefFromTheFirstSample) {
  PiConfig c;
  c.kvi = 0.0;
  c.kvp = 0.1;
  DoubleLoopPi pi(c);
  pi.reset();
  pi.update({0.0, 60.0, 0.0, 200.0});
  EXPECT_EQ(pi.current_reference_a(), 0.1 * (100.0 - 60.0));
  c.soft_start_s = -1e-3;
  EXPECT_NE(validate(c).message().find("soft_start_s"), std::string::npos);
}

TEST(DoubleLoopPi, DutyStaysInUnitInterval) {
  DoubleLoopPi pi(PiConfig{});
  for (double vo : {-50.0, 0.0, 50.0, 100.0, 150.0, 1e4})
    for (double il : {-30.0, 0.0, 10.0, 50.0}) {
      const double d = pi.update({0.0, vo, il, 200.0});
      EXPECT_GE(d, 0.0);
      EXPECT_LE(d, 1.0);
    }
}

TEST(PiConfig, ValidateNamesTheField) {
  PiConfig c;
  EXPECT_TRUE((validate(c)).ok());
  c.kvi = -1;
  EXPECT_NE(validate(c).message().find("kvi"), std::string::npos);
  c = PiConfig{};
  c.current_min_a = 30.0;
  EXPECT_NE(validate(c).message().find("current_min_a"), std::string::npos);
  EXPECT_THROW(DoubleLoopPi{c}, std::invalid_argument);
}

TEST(ConstantDuty, ReturnsItsDutyAndRefusesOutOfRange) {
  ConstantDuty d(0.42);
  EXPECT_EQ(d.update({}), 0.42);
  EXPECT_EQ(d.name(), "duty:0.42");
  EXPECT_THROW(ConstantDuty(1.5), std::invalid_argument);
  EXPECT_THROW(ConstantDuty(std::nan("")), std::invalid_argument);
}

}  // namespace
}  // namespace buckrl::control
