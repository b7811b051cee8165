#include "control/smc.hpp"

#include <gtest/gtest.h>

namespace buckrl::control {
namespace {

TEST(SlidingMode, FirstUpdateMatchesHandComputation) {
  SmcConfig c;  // Table I design values
  SlidingModeController smc(c);
  smc.reset();
  // At rest: no load estimate yet, e = 100 V, so iref = C lambda e = 150e-6 * 2500 * 100 =
  // 37.5 A (+ the integral's first step) clamped to 20 A; d = (0 + 0.6 * 2e-3 * 20 / 50e-6) /
  // 200 = 2.4 -> 1.
  EXPECT_EQ(smc.update({0.0, 0.0, 0.0, 200.0}), 1.0);
  EXPECT_EQ(smc.current_reference_a(), c.current_max_a);
  // At the reference with iL at the load current: the duty that holds iL is vo / Vin.
  smc.reset();
  const double d = smc.update({0.0, 100.0, 0.0, 200.0});
  EXPECT_NEAR(d, 0.5, 1e-12);
}

TEST(SlidingMode, DutyStaysInUnitIntervalAndReferenceInLimits) {
  SlidingModeController smc(SmcConfig{});
  smc.reset();
  int k = 0;
  for (double vo : {-50.0, 0.0, 50.0, 100.0, 150.0, 1e4})
    for (double il : {-30.0, 0.0, 10.0, 50.0}) {
      const double d = smc.update({k++ * 50e-6, vo, il, 200.0});
      EXPECT_GE(d, 0.0);
      EXPECT_LE(d, 1.0);
      EXPECT_LE(smc.current_reference_a(), 20.0);
      EXPECT_GE(smc.current_reference_a(), 0.0);
    }
}

TEST(SmcConfig, ValidateNamesTheField) {
  SmcConfig c;
  EXPECT_TRUE((validate(c)).ok());
  c.kappa = 1.5;
  EXPECT_NE(validate(c).message().find("kappa"), std::string::npos);
  EXPECT_THROW(SlidingModeController{c}, std::invalid_argument);
  c = SmcConfig{};
  c.inductance_h = 0.0;
  EXPECT_NE(validate(c).message().find("inductance_h"), std::string::npos);
}

}  // namespace
}  // namespace buckrl::control
