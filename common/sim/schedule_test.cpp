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
  EXPECT_TRUE((StepSchedule::validate({{0.0, 1.0}, {0.1, 2.0}})).ok());
  EXPECT_FALSE((StepSchedule::validate({})).ok());
  EXPECT_FALSE((StepSchedule::validate({{0.1, 1.0}, {0.1, 2.0}})).ok());
  EXPECT_FALSE((StepSchedule::validate({{0.0, std::nan("")}})).ok());
  EXPECT_FALSE((StepSchedule::validate({{-1.0, 1.0}})).ok());
}

}  // namespace
}  // namespace buckrl::sim
