#include "sim/plant_sampler.hpp"

#include <gtest/gtest.h>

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

}  // namespace
}  // namespace buckrl::sim
