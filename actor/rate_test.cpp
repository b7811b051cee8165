#include "actor/rate.hpp"

#include <gtest/gtest.h>

#include <stdexcept>

namespace buckrl::actor {
namespace {

TEST(ActorThrottle, ShareFollowsTheLearnersDebtAndTheLargerActorCount) {
  ActorThrottle t(0.0625, 2);
  // Nothing heard: the fill rate, shared with the launched two.
  EXPECT_DOUBLE_EQ(t.allowed_steps_per_s(), ActorThrottle::kFillStepsPerS / 2);
  t.on_learner(10000.0, 0.0, 5000.0, 2, 0);
  EXPECT_DOUBLE_EQ(t.allowed_steps_per_s(), 1.2 * 10000.0 / 0.0625 / 2);
  t.on_learner(10000.0, 5000.0, 5000.0, 2, 0);  // at the buffer's edge
  EXPECT_DOUBLE_EQ(t.allowed_steps_per_s(), 0.2 * 10000.0 / 0.0625 / 2);
  t.on_learner(10000.0, 1e9, 5000.0, 2, 0);
  EXPECT_DOUBLE_EQ(t.allowed_steps_per_s(), 0.05 * 10000.0 / 0.0625 / 2);
  // The learner has heard no actor yet: still share with the launched two.
  t.on_learner(10000.0, 0.0, 5000.0, 0, 0);
  EXPECT_DOUBLE_EQ(t.allowed_steps_per_s(), 1.2 * 10000.0 / 0.0625 / 2);
  t.on_learner(10000.0, 0.0, 5000.0, 4, 0);  // more actors than launched with: share with all
  EXPECT_DOUBLE_EQ(t.allowed_steps_per_s(), 1.2 * 10000.0 / 0.0625 / 4);
  t.on_learner(0.0, 0.0, 5000.0, 4, 0);  // not training yet: the fill rate, over all four
  EXPECT_DOUBLE_EQ(t.allowed_steps_per_s(), ActorThrottle::kFillStepsPerS / 4);
}

// One of two actors died: the survivor takes the whole share at once, and when the learner's
// rate then follows the survivor's inserts the allowance grows 20 % a period instead of
// shrinking (the death spiral the launched count caused).
TEST(ActorThrottle, TheSurvivorTakesUpADeadActorsShare) {
  ActorThrottle t(0.0625, 2);
  t.on_learner(6000.0, 0.0, 5000.0, 1, 1);
  EXPECT_DOUBLE_EQ(t.allowed_steps_per_s(), 1.2 * 6000.0 / 0.0625);
  double ups = 3000.0;  // the learner starved for a moment
  for (int period = 0; period < 10; ++period) {
    t.on_learner(ups, 0.0, 5000.0, 1, 1);
    ups = t.allowed_steps_per_s() * 0.0625;  // the learner trains what the survivor inserts
  }
  EXPECT_GT(ups, 3000.0 * 6.0);  // 1.2^10 = 6.2
  // The dead actor came back: two share again.
  t.on_learner(6000.0, 0.0, 5000.0, 2, 0);
  EXPECT_DOUBLE_EQ(t.allowed_steps_per_s(), 1.2 * 6000.0 / 0.0625 / 2);
}

TEST(ActorThrottle, TokenBucketHoldsTheRateAndLimitsTheBurst) {
  ActorThrottle t(0.0625, 1);
  t.on_learner(1000.0 * 0.0625 / 1.2, 0.0, 5000.0, 1, 0);  // allowed 1000 steps/s
  ASSERT_NEAR(t.allowed_steps_per_s(), 1000.0, 1e-9);
  // An actor stepping 16 envs as fast as the throttle lets it, on a simulated clock.
  double now = 0.0;
  std::size_t steps = 0;
  while (now < 10.0) {
    now += t.charge(now, 16);  // sleep as told
    steps += 16;
  }
  EXPECT_NEAR(steps / now, 1000.0, 1000.0 * 0.02);
  // After a second of idling it may catch up only 50 ms worth (50 steps) without sleeping.
  now += 1.0;
  std::size_t free_steps = 0;
  for (double sleep = t.charge(now, 1); sleep == 0.0; sleep = t.charge(now, 1)) ++free_steps;
  EXPECT_LE(free_steps, 51u);
  EXPECT_GE(free_steps, 49u);
}

}  // namespace
}  // namespace buckrl::actor
