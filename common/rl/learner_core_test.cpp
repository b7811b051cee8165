#include "rl/learner_core.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

namespace buckrl::rl {
namespace {

LearnerCoreConfig small() {
  LearnerCoreConfig c;
  c.replay.capacity = 1000;
  c.replay_seed = 3;
  c.batch_size = 8;
  c.updates_per_insert = 0.25;  // 4 inserts per update
  c.min_replay = 20;
  return c;
}

std::unique_ptr<Critic> critic() {
  Architecture a;
  a.kind = CriticKind::kMlp;
  a.obs_dim = 2;
  a.num_actions = 3;
  a.hidden = {8};
  return make_critic(a, Matrix::Zero(3, 1), 1);
}

struct Data {
  std::vector<float> o{0.1f, 0.2f}, n{0.3f, 0.4f};
  TransitionView view(float reward) { return {o, 1, reward, 0.9f, n}; }
};

TEST(LearnerCore, TrainsExactlyWhatTheInsertsPaidForAfterWarmUp) {
  LearnerCore core(small(), critic());
  Data d;
  for (int i = 0; i < 19; ++i) ASSERT_TRUE(core.insert(d.view(0.1f * i)).ok());
  int done = -1;
  std::uint64_t calls = 0, last = 0;
  const auto count = [&](std::uint64_t updates) {
    ++calls;
    EXPECT_EQ(updates, last + 1);
    last = updates;
  };
  EXPECT_TRUE(core.train(100, count, &done).ok());
  EXPECT_EQ(done, 0);  // warm-up inserts buy nothing
  for (int i = 0; i < 41; ++i) ASSERT_TRUE(core.insert(d.view(0.5f)).ok());
  EXPECT_TRUE(core.train(std::numeric_limits<int>::max(), count, &done).ok());
  EXPECT_EQ(done, 10);  // a round of 41 inserts that ended warm: 10.25 updates
  EXPECT_EQ(calls, 10u);
  EXPECT_EQ(core.dqn().updates(), 10u);
  EXPECT_NEAR(core.limiter().owed(), 0.25, 1e-9);
}

TEST(LearnerCore, MaxUpdatesBoundsOneCallAndTheRestWaits) {
  LearnerCore core(small(), critic());
  Data d;
  for (int i = 0; i < 100; ++i) ASSERT_TRUE(core.insert(d.view(1.0f)).ok());
  int done = 0;
  EXPECT_TRUE(core.train(
                      3, [](std::uint64_t) {}, &done)
                  .ok());
  EXPECT_EQ(done, 3);
  EXPECT_TRUE(core.train(
                      1000, [](std::uint64_t) {}, &done)
                  .ok());
  EXPECT_EQ(done, 22);  // one round of 100 inserts that ended warm: all paid, 25 updates
  const UpdateMeans m = core.take_means();
  EXPECT_EQ(m.updates, 25);
  EXPECT_TRUE(std::isfinite(m.loss));
  EXPECT_GE(m.grad_norm, 0.0);
  EXPECT_EQ(core.take_means().updates, 0);  // reset
}

TEST(LearnerCore, ARefusedTransitionIsReportedAndNotPaidFor) {
  LearnerCore core(small(), critic());
  Data d;
  for (int i = 0; i < 20; ++i) ASSERT_TRUE(core.insert(d.view(1.0f)).ok());
  const double owed = core.limiter().owed();
  const Status s = core.insert(d.view(std::numeric_limits<float>::quiet_NaN()));
  EXPECT_FALSE(s.ok());
  EXPECT_FALSE(s.message().empty());
  EXPECT_EQ(core.limiter().owed(), owed);
  EXPECT_FALSE(core.insert(d.view(1.0f), -1.0).ok());  // negative priority
  EXPECT_EQ(core.replay().size(), 20u);
}

}  // namespace
}  // namespace buckrl::rl
