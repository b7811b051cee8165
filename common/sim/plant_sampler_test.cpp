#include "sim/plant_sampler.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

namespace buckrl::sim {
namespace {

PlantRanges wide() {
  PlantRanges r;
  r.vin_v = {150.0, 250.0};
  r.inductance_h = {1e-3, 3e-3};
  r.capacitance_f = {100e-6, 200e-6};
  r.resistive_load = true;
  r.load_resistance_ohm = {50.0, 500.0};
  r.p_cpl_w = {100.0, 900.0};
  return r;
}

TEST(PlantSampler, SameSeedSameDraws) {
  PlantSampler a({}, wide(), 100.0, 42), b({}, wide(), 100.0, 42), c({}, wide(), 100.0, 43);
  bool differs = false;
  for (int i = 0; i < 50; ++i) {
    const PlantDraw x = a.sample(), y = b.sample(), z = c.sample();
    EXPECT_EQ(x.plant.inductance_h, y.plant.inductance_h);
    EXPECT_EQ(x.p_cpl_w, y.p_cpl_w);
    differs |= x.plant.inductance_h != z.plant.inductance_h;
  }
  EXPECT_TRUE(differs);
}

TEST(PlantSampler, DrawsStayInRangesAndArePhysical) {
  PlantRanges r = wide();
  PlantSampler s({}, r, 100.0, 7);
  double l_min = 1, l_max = 0;
  for (int i = 0; i < 2000; ++i) {
    const PlantDraw d = s.sample();
    EXPECT_GE(d.plant.vin_v, r.vin_v.lo);
    EXPECT_LE(d.plant.vin_v, r.vin_v.hi);
    EXPECT_GE(d.plant.capacitance_f, r.capacitance_f.lo);
    EXPECT_LE(d.plant.capacitance_f, r.capacitance_f.hi);
    EXPECT_GE(d.plant.load_resistance_ohm, r.load_resistance_ohm.lo);
    EXPECT_GE(d.p_cpl_w, r.p_cpl_w.lo);
    EXPECT_LE(d.p_cpl_w, r.p_cpl_w.hi);
    EXPECT_EQ(s.reject_reason(d), "");
    EXPECT_LE(100.0 / d.plant.vin_v, r.max_steady_duty);
    l_min = std::min(l_min, d.plant.inductance_h);
    l_max = std::max(l_max, d.plant.inductance_h);
  }
  EXPECT_LT(l_min, 1.1e-3);  // covers the range
  EXPECT_GT(l_max, 2.9e-3);
}

TEST(PlantSampler, RejectsInputVoltageWithoutHeadroom) {
  PlantRanges r;
  r.vin_v = {90.0, 120.0};  // duty 100/Vin > 0.9 below 111 V
  PlantSampler s({}, r, 100.0, 1);
  for (int i = 0; i < 200; ++i) EXPECT_GE(s.sample().plant.vin_v, 100.0 / 0.9);
  EXPECT_GT(s.rejected(), 0u);
}

TEST(PlantSampler, RefusesImpossibleRanges) {
  PlantRanges r;
  r.vin_v = {50.0, 60.0};
  PlantSampler s({}, r, 100.0, 1);
  EXPECT_THROW(s.sample(), std::runtime_error);
  r = PlantRanges{};
  r.inductance_h = {-1.0, 1e-3};
  EXPECT_THROW(PlantSampler({}, r, 100.0, 1), std::invalid_argument);
}

// Parasitic and platform ranges draw within their bounds; an absent one keeps the nominal's
// value, and ranges that draw nothing leave the plant stream as it was without them.
TEST(PlantSampler, ParasiticAndPlatformRangesDrawInsideAndAbsentOnesKeepTheNominal) {
  PlantParams nominal;
  nominal.switch_resistance_ohm = 0.05;
  PlatformConfig platform;
  platform.dpwm_counts = 5000;
  platform.vo.noise_rms = 0.037;
  PlantRanges r = wide();
  r.capacitor_esr_ohm = Range{0.02, 0.2};
  r.dead_time_s = Range{0.0, 4e-7};
  r.platform.delay_periods = Range{0.0, 1.0};
  r.platform.il.gain_error = Range{-0.01, 0.01};
  ASSERT_TRUE(validate(r).ok()) << validate(r).message();
  PlantSampler s(nominal, r, 100.0, 3, platform);
  double delay_min = 1.0, delay_max = 0.0;
  for (int i = 0; i < 500; ++i) {
    const PlantDraw d = s.sample();
    EXPECT_GE(d.plant.capacitor_esr_ohm, 0.02);
    EXPECT_LE(d.plant.capacitor_esr_ohm, 0.2);
    EXPECT_LE(d.plant.dead_time_s, 4e-7);
    EXPECT_EQ(d.plant.switch_resistance_ohm, 0.05);  // absent range: the nominal's
    EXPECT_LE(std::fabs(d.platform.il.gain_error), 0.01);
    EXPECT_EQ(d.platform.vo.noise_rms, 0.037);
    EXPECT_EQ(d.platform.dpwm_counts, 5000);
    delay_min = std::min(delay_min, d.platform.delay_periods);
    delay_max = std::max(delay_max, d.platform.delay_periods);
  }
  EXPECT_LT(delay_min, 0.05);
  EXPECT_GT(delay_max, 0.95);
  PlantRanges fixed = wide();
  fixed.capacitor_esr_ohm = Range{0.1, 0.1};
  fixed.platform.delay_periods = Range{1.0, 1.0};
  PlantSampler a({}, wide(), 100.0, 9), b({}, fixed, 100.0, 9);
  for (int i = 0; i < 50; ++i) {
    const PlantDraw x = a.sample(), y = b.sample();
    EXPECT_EQ(x.plant.inductance_h, y.plant.inductance_h);
    EXPECT_EQ(y.plant.capacitor_esr_ohm, 0.1);
    EXPECT_EQ(y.platform.delay_periods, 1.0);
  }
  r.platform.delay_periods = Range{0.0, 2.0};
  EXPECT_NE(validate(r).message().find("delay_periods"), std::string::npos);
  r.platform.delay_periods.reset();
  r.dead_time_s = Range{-1e-7, 1e-7};
  EXPECT_NE(validate(r).message().find("dead_time_s"), std::string::npos);
}

}  // namespace
}  // namespace buckrl::sim
