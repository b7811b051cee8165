#include "learner/index_assigner.hpp"

#include <gtest/gtest.h>

#include <set>

namespace buckrl::learner {
namespace {

const auto kNoneHeld = [](std::int32_t) { return false; };

// Identical containers asking at once get distinct indices, lowest first, and epsilons spread
// over the expected count; asking again changes nothing.
TEST(IndexAssigner, GivesDistinctLowestIndicesAndRepeatsAGrant) {
  IndexAssigner a(4);
  std::set<std::int32_t> got;
  for (std::uint64_t inc = 100; inc < 104; ++inc) {
    const auto g = a.assign(inc, 0.0, kNoneHeld);
    ASSERT_TRUE(g);
    EXPECT_EQ(g->num_actors, 4);
    got.insert(g->index);
  }
  EXPECT_EQ(got, (std::set<std::int32_t>{0, 1, 2, 3}));
  EXPECT_EQ(a.assign(102, 1.0, kNoneHeld)->index, 2);
  EXPECT_EQ(a.grants(), 4u);
  // A fifth actor beyond the expected four: its epsilon is spread over five.
  const auto fifth = a.assign(104, 1.0, kNoneHeld);
  EXPECT_EQ(fifth->index, 4);
  EXPECT_EQ(fifth->num_actors, 5);
}

// A restarted container takes its dead predecessor's index, and indices of actors started by
// hand are skipped.
TEST(IndexAssigner, ARestartTakesTheDeadActorsIndexAndHandStartedIndicesAreSkipped) {
  IndexAssigner a(3);
  const auto by_hand = [](std::int32_t i) { return i == 0; };
  EXPECT_EQ(a.assign(1, 0.0, by_hand)->index, 1);
  EXPECT_EQ(a.assign(2, 0.0, by_hand)->index, 2);
  a.announced(1, 1);
  a.announced(2, 2);
  EXPECT_EQ(a.release_index(1), std::optional<std::uint64_t>(1));
  EXPECT_EQ(a.assign(3, 5.0, by_hand)->index, 1);
  EXPECT_FALSE(a.release_index(0));  // the hand-started actor had no grant
}

// A grant whose actor never announced itself is freed after the grace; an announced one stays.
TEST(IndexAssigner, UnannouncedGrantsExpireAnnouncedOnesStay) {
  IndexAssigner a(2, 1024, 30.0);
  a.assign(10, 0.0, kNoneHeld);
  a.assign(11, 0.0, kNoneHeld);
  a.announced(1, 11);
  EXPECT_TRUE(a.expire(29.0).empty());
  EXPECT_EQ(a.expire(31.0), std::vector<std::uint64_t>{10});
  EXPECT_EQ(a.assign(12, 31.0, kNoneHeld)->index, 0);
  a.announced(0, 999);  // an announcement of another process does not keep grant 12
  EXPECT_EQ(a.expire(62.0), std::vector<std::uint64_t>{12});
}

// Forged joins cannot grow the table past its bound.
TEST(IndexAssigner, AFullTableRefusesNewJoins) {
  IndexAssigner a(1, 8);
  for (std::uint64_t inc = 1; inc <= 8; ++inc) ASSERT_TRUE(a.assign(inc, 0.0, kNoneHeld));
  EXPECT_FALSE(a.assign(9, 0.0, kNoneHeld));
  EXPECT_TRUE(a.assign(3, 0.0, kNoneHeld));  // a known one still gets its grant
  EXPECT_THROW(IndexAssigner(0), std::invalid_argument);
}

}  // namespace
}  // namespace buckrl::learner
