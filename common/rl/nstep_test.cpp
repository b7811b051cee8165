#include "rl/nstep.hpp"

#include <gtest/gtest.h>

#include <vector>

namespace buckrl::rl {
namespace {

struct Out {
  float obs, reward, discount, next;
  std::int32_t action;
  bool terminated, truncated;
};

// Feeds a hand-made trajectory: observation k is the float k, reward k is 1, 2, 4, 8, ...
std::vector<Out> run(int n, double gamma, int steps, bool terminate, bool truncate) {
  NStepAccumulator acc(n, gamma, 1);
  std::vector<Out> out;
  std::vector<float> obs(steps + 1);
  for (int k = 0; k <= steps; ++k) obs[k] = float(k);
  for (int k = 0; k < steps; ++k) {
    const bool last = k == steps - 1;
    acc.add(&obs[k], k, float(1 << k), &obs[k + 1], last && terminate, last && truncate,
            [&](const NStepTransition& t) {
              out.push_back({t.obs[0], t.reward, t.discount, t.next_obs[0], t.action, t.terminated,
                             t.truncated});
            });
  }
  return out;
}

// The flags say why a window ended: only the windows flushed at the episode's end carry them.
TEST(NStep, FlagsMarkTheWindowsFlushedAtTheEnd) {
  for (bool terminate : {true, false}) {
    const auto out = run(3, 0.5, 5, terminate, !terminate);
    ASSERT_EQ(out.size(), 5u);
    for (std::size_t k = 0; k < out.size(); ++k) {
      const bool flushed = k >= 2;  // steps 2, 3, 4 were pending when the episode ended
      EXPECT_EQ(out[k].terminated, flushed && terminate) << k;
      EXPECT_EQ(out[k].truncated, flushed && !terminate) << k;
    }
  }
}

TEST(NStep, ThreeStepReturnsWithTermination) {
  const auto out = run(3, 0.5, 5, true, false);
  ASSERT_EQ(out.size(), 5u);
  // t=0: 1 + 0.5*2 + 0.25*4 = 3, bootstrap from s3 with 0.125.
  EXPECT_FLOAT_EQ(out[0].reward, 3.0f);
  EXPECT_FLOAT_EQ(out[0].discount, 0.125f);
  EXPECT_FLOAT_EQ(out[0].next, 3.0f);
  EXPECT_EQ(out[0].action, 0);
  // t=1: 2 + 0.5*4 + 0.25*8 = 6 -> s4.
  EXPECT_FLOAT_EQ(out[1].reward, 6.0f);
  EXPECT_FLOAT_EQ(out[1].next, 4.0f);
  // Terminal window: t=2: 4 + 0.5*8 + 0.25*16 = 12, discount 0 (terminated).
  EXPECT_FLOAT_EQ(out[2].reward, 12.0f);
  EXPECT_FLOAT_EQ(out[2].discount, 0.0f);
  EXPECT_FLOAT_EQ(out[3].reward, 8.0f + 8.0f);
  EXPECT_FLOAT_EQ(out[3].discount, 0.0f);
  EXPECT_FLOAT_EQ(out[4].reward, 16.0f);
  EXPECT_FLOAT_EQ(out[4].discount, 0.0f);
  EXPECT_FLOAT_EQ(out[4].next, 5.0f);
}

TEST(NStep, TruncationBootstrapsWithShorterDiscounts) {
  const auto out = run(3, 0.5, 5, false, true);
  ASSERT_EQ(out.size(), 5u);
  EXPECT_FLOAT_EQ(out[2].reward, 12.0f);
  EXPECT_FLOAT_EQ(out[2].discount, 0.125f);  // full window, still bootstraps
  EXPECT_FLOAT_EQ(out[3].reward, 16.0f);
  EXPECT_FLOAT_EQ(out[3].discount, 0.25f);  // two steps to the cut
  EXPECT_FLOAT_EQ(out[4].reward, 16.0f);
  EXPECT_FLOAT_EQ(out[4].discount, 0.5f);  // one step
  for (const auto& o : out) EXPECT_FLOAT_EQ(o.next, std::min(o.obs + 3, 5.0f));
}

TEST(NStep, OneStepIsPlainDqn) {
  const auto out = run(1, 0.9, 3, false, false);
  ASSERT_EQ(out.size(), 3u);
  for (int k = 0; k < 3; ++k) {
    EXPECT_FLOAT_EQ(out[k].reward, float(1 << k));
    EXPECT_FLOAT_EQ(out[k].discount, 0.9f);
    EXPECT_FLOAT_EQ(out[k].next, float(k + 1));
  }
}

}  // namespace
}  // namespace buckrl::rl
