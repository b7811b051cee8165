#include "sim/schedule.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace buckrl::sim {
namespace {

TEST(StepSchedule, ValueAtHoldsTheLastStep) {
  StepSchedule s({{0.0, 300.0}, {0.08, 900.0}, {0.14, 300.0}});
  EXPECT_EQ(s.value_at(0.0), 300.0);
  EXPECT_EQ(s.value_at(0.0799999), 300.0);
  EXPECT_EQ(s.value_at(0.08), 900.0);
  EXPECT_EQ(s.value_at(0.1), 900.0);
  EXPECT_EQ(s.value_at(0.14), 300.0);
  EXPECT_EQ(s.value_at(5.0), 300.0);
}

TEST(StepSchedule, NextChangeIsStrictlyInsideTheInterval) {
  StepSchedule s({{0.0, 1.0}, {0.08, 2.0}});
  EXPECT_EQ(s.next_change(0.0, 0.1), 0.08);
  EXPECT_EQ(s.next_change(0.08, 0.1), 0.1);
  EXPECT_EQ(s.next_change(0.0, 0.05), 0.05);
}

TEST(StepSchedule, ValidateRefusesDisorderAndNonFinite) {
  EXPECT_EQ(StepSchedule::validate({{0.0, 1.0}, {0.1, 2.0}}), "");
  EXPECT_NE(StepSchedule::validate({}), "");
  EXPECT_NE(StepSchedule::validate({{0.1, 1.0}, {0.1, 2.0}}), "");
  EXPECT_NE(StepSchedule::validate({{0.0, std::nan("")}}), "");
  EXPECT_NE(StepSchedule::validate({{-1.0, 1.0}}), "");
}

}  // namespace
}  // namespace buckrl::sim
