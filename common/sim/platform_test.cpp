#include "sim/platform.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

namespace buckrl::sim {
namespace {

TEST(Platform, AllZeroPassesEveryValueThroughBitForBit) {
  Platform p(PlatformConfig{});
  EXPECT_TRUE(p.config().ideal());
  for (double x : {0.0, -0.0, 1e-300, 99.987654321, -3.5}) {
    EXPECT_EQ(std::signbit(p.read(p.config().vo, x)), std::signbit(x));
    EXPECT_EQ(p.read(p.config().vo, x), x);
  }
  for (double d : {0.0, 0.123456789, 1.0}) EXPECT_EQ(p.apply(d), d);
}

TEST(Platform, TheAdcReadsWholeStepsOfItsRangeAndClips) {
  PlatformConfig c;
  c.vo = {12, 0.0, 150.0};
  Platform p(c);
  const double lsb = 150.0 / 4096.0;
  EXPECT_DOUBLE_EQ(c.vo.lsb(), lsb);
  for (double x : {0.01, 37.3, 100.0, 100.02, 149.9}) {
    const double r = p.read(p.config().vo, x);
    EXPECT_LE(std::fabs(r - x), 0.5 * lsb + 1e-12) << x;
    const double steps = r / lsb;
    EXPECT_NEAR(steps, std::round(steps), 1e-9) << x;  // a whole number of LSBs
  }
  EXPECT_EQ(p.read(p.config().vo, -5.0), 0.0);                   // below the range
  EXPECT_DOUBLE_EQ(p.read(p.config().vo, 500.0), 4095.0 * lsb);  // the top code
}

TEST(Platform, GainAndOffsetErrorsShiftTheReading) {
  PlatformConfig c;
  c.il.gain_error = 0.02;
  c.il.offset = -0.1;
  Platform p(c);
  EXPECT_DOUBLE_EQ(p.read(p.config().il, 10.0), 10.1);
}

TEST(Platform, NoiseHasTheConfiguredSpreadAndRestartsWithReset) {
  PlatformConfig c;
  c.vo.noise_rms = 0.1;
  Platform p(c);
  const int n = 20000;
  double sum = 0, sq = 0, first = 0;
  for (int i = 0; i < n; ++i) {
    const double e = p.read(p.config().vo, 100.0) - 100.0;
    if (i == 0) first = e;
    sum += e;
    sq += e * e;
  }
  const double mean = sum / n, sd = std::sqrt(sq / n - mean * mean);
  EXPECT_NEAR(mean, 0.0, 4 * 0.1 / std::sqrt(n));
  EXPECT_NEAR(sd, 0.1, 0.005);  // the sample spread of 20000 draws is within 2 % of sigma
  p.reset();
  EXPECT_EQ(p.read(p.config().vo, 100.0) - 100.0, first);  // the same stream again
}

TEST(Platform, TheDpwmMakesWholeTimerCounts) {
  PlatformConfig c;
  c.dpwm_counts = 100;
  Platform p(c);
  EXPECT_DOUBLE_EQ(p.apply(0.4567), 0.46);
  EXPECT_DOUBLE_EQ(p.apply(0.4549), 0.45);
  EXPECT_DOUBLE_EQ(p.apply(1.0), 1.0);
}

TEST(Platform, AOnePeriodDelayAppliesEachDutyOnePeriodLate) {
  PlatformConfig c;
  c.delay_periods = 1.0;
  Platform p(c);
  EXPECT_EQ(p.apply(0.3), 0.0);  // the register held 0 at the first period
  EXPECT_EQ(p.apply(0.7), 0.3);
  EXPECT_EQ(p.apply(0.2), 0.7);
  p.reset();
  EXPECT_EQ(p.apply(0.9), 0.0);
}

TEST(Platform, AMidPeriodUpdateCutsOrStretchesTheCurrentPulse) {
  PlatformConfig c;
  c.delay_periods = 0.5;
  Platform p(c);
  EXPECT_EQ(p.apply(0.3), 0.0);  // the old duty 0 ended before mid-period: the pulse stays 0
  EXPECT_EQ(p.apply(0.7), 0.3);  // old 0.3 ended before mid-period
  EXPECT_EQ(p.apply(0.6), 0.6);  // still on at mid-period: the new compare value 0.6 ends it
  EXPECT_EQ(p.apply(0.2), 0.5);  // the new value is already passed: it opens at once, at 0.5
}

// The anti-alias filter against the RC circuit's closed forms: a step charges it as
// 1 - exp(-t / tau) however the time is cut; a ramp of slope s comes out s tau late.
TEST(SensorFilter, AStepChargesItAsAnRcAndARampLagsByTau) {
  PlatformConfig c;
  c.vo.filter_hz = 1e3;
  const double tau = c.vo.filter_tau_s();
  EXPECT_NEAR(tau, 1.0 / (2.0 * M_PI * 1e3), 1e-15);
  SensorFilter f(c);
  ASSERT_TRUE(f.any());
  f.reset({0.0, 2.0, 3.0});
  for (double h : {0.1 * tau, 0.4 * tau, tau})  // 1.5 tau in all
    f.advance({1.0, 2.0, 3.0}, {1.0, 2.0, 3.0}, h);
  const AdcReading step = f.output({1.0, 7.0, 8.0});
  EXPECT_NEAR(step.vo_v, 1.0 - std::exp(-1.5), 1e-12);
  EXPECT_EQ(step.il_a, 7.0);  // no filter on iL or Vin: the true values pass through
  EXPECT_EQ(step.vin_v, 8.0);

  SensorFilter ramp(c);
  ramp.reset({0.0, 0.0, 0.0});
  const double slope = 100.0, h = 0.25 * tau;  // V/s
  for (int k = 0; k < 80; ++k)                 // 20 tau
    ramp.advance({slope * k * h, 0, 0}, {slope * (k + 1) * h, 0, 0}, h);
  const double x_end = slope * 80 * h;
  EXPECT_NEAR(ramp.output({x_end, 0, 0}).vo_v, x_end - slope * tau * (1.0 - std::exp(-20.0)),
              1e-12);
  ramp.advance({x_end, 0, 0}, {x_end, 0, 0}, 0.0);  // a zero-length interval changes nothing
  EXPECT_NEAR(ramp.output({0, 0, 0}).vo_v, x_end - slope * tau, 1e-9);
}

TEST(Platform, BadSettingsAreRefusedNamingTheField) {
  auto why = [](auto&& spoil) {
    PlatformConfig c;
    spoil(c);
    return validate(c).message();
  };
  EXPECT_NE(why([](PlatformConfig& c) { c.delay_periods = 1.5; }).find("delay_periods"),
            std::string::npos);
  EXPECT_NE(why([](PlatformConfig& c) { c.delay_periods = NAN; }).find("delay_periods"),
            std::string::npos);
  EXPECT_NE(why([](PlatformConfig& c) { c.dpwm_counts = -1; }).find("dpwm_counts"),
            std::string::npos);
  EXPECT_NE(why([](PlatformConfig& c) { c.il.bits = 30; }).find("il.bits"), std::string::npos);
  EXPECT_NE(why([](PlatformConfig& c) {
              c.vo = {12, 10.0, 10.0};
            }).find("vo.max"),
            std::string::npos);
  EXPECT_NE(why([](PlatformConfig& c) { c.vin.noise_rms = -1.0; }).find("vin.noise_rms"),
            std::string::npos);
  EXPECT_NE(why([](PlatformConfig& c) { c.vo.gain_error = 0.7; }).find("vo.gain_error"),
            std::string::npos);
  EXPECT_NE(why([](PlatformConfig& c) { c.il.filter_hz = -1.0; }).find("il.filter_hz"),
            std::string::npos);
  EXPECT_NE(why([](PlatformConfig& c) { c.vin.filter_hz = INFINITY; }).find("vin"),
            std::string::npos);
  PlatformConfig bad;
  bad.delay_periods = 2.0;
  EXPECT_THROW(Platform{bad}, std::invalid_argument);
}

}  // namespace
}  // namespace buckrl::sim
