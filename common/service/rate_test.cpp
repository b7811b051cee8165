#include "service/rate.hpp"

#include <gtest/gtest.h>

#include <stdexcept>

namespace buckrl::service {
namespace {

TEST(RateLimiter, PaysExactlyTheRatioAfterWarmUpAndNeverMore) {
  RateLimiter r(0.0625, 1000, 5000);  // 16 transitions per update
  r.inserted(999, 999);
  EXPECT_FALSE(r.can_update(999));  // warm-up inserts buy nothing
  EXPECT_EQ(r.owed(), 0.0);
  std::uint64_t size = 999;
  int updates = 0;
  for (int k = 0; k < 100; ++k) {  // 100 batches of 256
    size += 256;
    r.inserted(256, size);
    while (r.can_update(size)) {
      r.updated();
      ++updates;
    }
  }
  EXPECT_EQ(updates, 100 * 256 / 16);
  EXPECT_NEAR(r.owed(), 0.0, 1e-9);  // 25 600 inserts bought 1 600 updates, all taken
  r.inserted(8, size + 8);           // half an update's worth: owed, not yet payable
  EXPECT_NEAR(r.owed(), 0.5, 1e-9);
  EXPECT_FALSE(r.can_update(size + 8));
  r.inserted(8, size + 16);
  EXPECT_TRUE(r.can_update(size + 16));
}

TEST(RateLimiter, DebtIsCappedAtTheBufferSoAStalledLearnerDoesNotRunAhead) {
  RateLimiter r(0.5, 1, 100);
  r.inserted(1'000'000, 1'000'000);  // the learner stalled while actors kept inserting
  EXPECT_EQ(r.owed(), r.max_owed());
  int updates = 0;
  while (r.can_update(1'000'000)) r.updated(), ++updates;
  EXPECT_EQ(updates, 100);  // the buffer, not 500 000
  EXPECT_THROW(RateLimiter(0.0, 1, 100), std::invalid_argument);
  EXPECT_THROW(RateLimiter(0.1, 1, 0.5), std::invalid_argument);
}

TEST(ActorThrottle, ShareFollowsTheLearnersDebtAndTheLargerActorCount) {
  ActorThrottle t(0.0625, 2);
  EXPECT_EQ(t.allowed_steps_per_s(), 0.0);  // nothing heard: unthrottled
  t.on_learner(10000.0, 0.0, 5000.0, 2);
  EXPECT_DOUBLE_EQ(t.allowed_steps_per_s(), 1.2 * 10000.0 / 0.0625 / 2);
  t.on_learner(10000.0, 5000.0, 5000.0, 2);  // at the buffer's edge
  EXPECT_DOUBLE_EQ(t.allowed_steps_per_s(), 0.2 * 10000.0 / 0.0625 / 2);
  t.on_learner(10000.0, 1e9, 5000.0, 2);
  EXPECT_DOUBLE_EQ(t.allowed_steps_per_s(), 0.05 * 10000.0 / 0.0625 / 2);
  // The learner has heard no actor yet: still share with the launched two.
  t.on_learner(10000.0, 0.0, 5000.0, 0);
  EXPECT_DOUBLE_EQ(t.allowed_steps_per_s(), 1.2 * 10000.0 / 0.0625 / 2);
  t.on_learner(10000.0, 0.0, 5000.0, 4);  // more actors than launched with: share with all
  EXPECT_DOUBLE_EQ(t.allowed_steps_per_s(), 1.2 * 10000.0 / 0.0625 / 4);
  t.on_learner(0.0, 0.0, 5000.0, 2);  // not training yet
  EXPECT_EQ(t.allowed_steps_per_s(), 0.0);
}

TEST(ActorThrottle, TokenBucketHoldsTheRateAndLimitsTheBurst) {
  ActorThrottle t(0.0625, 1);
  t.on_learner(1000.0 * 0.0625 / 1.2, 0.0, 5000.0, 1);  // allowed 1000 steps/s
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
}  // namespace buckrl::service
