#include "rl/rate_limiter.hpp"

#include <gtest/gtest.h>

#include <stdexcept>

namespace buckrl::rl {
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

}  // namespace
}  // namespace buckrl::rl
