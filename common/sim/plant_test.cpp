#include "sim/plant.hpp"

#include <gtest/gtest.h>

namespace buckrl::sim {
namespace {

TEST(CplCurrent, IsConstantPowerAboveCutoffAndResistiveBelow) {
  const double vmin = 50.0, p = 900.0;
  EXPECT_DOUBLE_EQ(cpl_current(100.0, p, vmin), 9.0);
  EXPECT_DOUBLE_EQ(cpl_current(25.0, p, vmin), 25.0 * p / (vmin * vmin));
  EXPECT_DOUBLE_EQ(cpl_current(-5.0, p, vmin), 0.0);
}

TEST(CplCurrent, IsContinuousAtCutoff) {
  const double vmin = 50.0, p = 300.0, eps = 1e-9;
  EXPECT_NEAR(cpl_current(vmin - eps, p, vmin), cpl_current(vmin + eps, p, vmin), 1e-9);
  EXPECT_DOUBLE_EQ(cpl_current(vmin, p, vmin), p / vmin);
}

TEST(CplCurrent, ArrayFormMatchesScalar) {
  Eigen::ArrayXd v(4), p(4), vmin(4);
  v << 10, 49.9, 50, 120;
  p << 300, 300, 900, 500;
  vmin.setConstant(50);
  const Eigen::ArrayXd i = cpl_current(v, p, vmin);
  for (int k = 0; k < 4; ++k) EXPECT_DOUBLE_EQ(i[k], cpl_current(v[k], p[k], 50.0)) << k;
}

TEST(PlantRhs, MatchesEquationOneByHand) {
  PlantParams p;
  p.load_resistance_ohm = 20.0;
  p.inductor_resistance_ohm = 0.1;
  SegmentInput u{0.6, 200.0, 500.0};
  PlantState x{5.0, 98.0, false};
  double dil = 0, dvo = 0;
  plant_rhs(p, u, x, dil, dvo);
  EXPECT_NEAR(dil, (0.6 * 200.0 - 98.0 - 0.1 * 5.0) / 2e-3, 1e-9);
  EXPECT_NEAR(dvo, (5.0 - 98.0 / 20.0 - 500.0 / 98.0) / 150e-6, 1e-6);
  x.dcm = true;
  plant_rhs(p, u, x, dil, dvo);
  EXPECT_EQ(dil, 0.0);
}

TEST(LumpedUncertainty, IsZeroAtNominal) {
  PlantParams p;
  SegmentInput u{0.5, 200.0, 300.0};
  const Uncertainty d = lumped_uncertainty(p, u, p, u, {3.0, 100.0, false});
  EXPECT_EQ(d.d1_a_per_s, 0.0);
  EXPECT_EQ(d.d2_v_per_s, 0.0);
}

TEST(LumpedUncertainty, MatchesEquationFourOffNominal) {
  PlantParams nominal;
  nominal.load_resistance_ohm = 50.0;
  PlantParams actual = nominal;
  actual.inductance_h = 1.5e-3;
  actual.capacitance_f = 120e-6;
  actual.vin_v = 190.0;
  actual.load_resistance_ohm = 40.0;
  const double mu = 0.55, il = 6.0, vo = 97.0, p = 700.0, p0 = 300.0;
  const Uncertainty d =
      lumped_uncertainty(actual, {mu, 190.0, p}, nominal, {mu, 200.0, p0}, {il, vo, false});
  const double L = 1.5e-3, L0 = 2e-3, C = 120e-6, C0 = 150e-6, R = 40.0, R0 = 50.0;
  // eq. (4), with the v_o factor the printed equation drops from its second d1 term.
  const double d1 = (190.0 / L - 200.0 / L0) * mu + (1.0 / L0 - 1.0 / L) * vo;
  const double d2 = (1.0 / C - 1.0 / C0) * il + (-1.0 / (C * R) + 1.0 / (C0 * R0)) * vo -
                    p / (C * vo) + p0 / (C0 * vo);
  EXPECT_NEAR(d.d1_a_per_s, d1, 1e-6 * std::abs(d1));
  EXPECT_NEAR(d.d2_v_per_s, d2, 1e-6 * std::abs(d2));
  EXPECT_GT(std::abs(d.d1_a_per_s), 1.0);
  EXPECT_GT(std::abs(d.d2_v_per_s), 1.0);
}

TEST(Validate, NamesTheBadField) {
  PlantParams p;
  EXPECT_TRUE((validate(p)).ok());
  p.inductance_h = -1e-3;
  EXPECT_NE(validate(p).message().find("inductance_h"), std::string::npos);
  p = PlantParams{};
  p.capacitance_f = std::nan("");
  EXPECT_NE(validate(p).message().find("capacitance_f"), std::string::npos);
  p = PlantParams{};
  p.load_resistance_ohm = 0.0;
  EXPECT_NE(validate(p).message().find("load_resistance_ohm"), std::string::npos);
}

}  // namespace
}  // namespace buckrl::sim
