#include "rl/collector.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace buckrl::rl {
namespace {

struct Rig {
  EnvConfig env;
  ActionSpace actions{ActionConfig::authors_duties()};
  ConverterEnv converter;
  std::unique_ptr<Critic> online, target;
  explicit Rig(int n_envs, double episode_s, std::uint64_t seed = 3)
      : env(config(n_envs, episode_s)),
        converter(env, {}, {}, actions, {}, {}, 100.0, seed),
        online(make_critic(arch(converter), actions.features(), 11)),
        target(make_critic(arch(converter), actions.features(), 12)) {}
  static EnvConfig config(int n, double episode_s) {
    EnvConfig e;
    e.num_envs = n;
    e.episode_s = episode_s;
    e.start_rest_prob = 0.0;
    return e;
  }
  Architecture arch(const ConverterEnv& c) const {
    Architecture a;
    a.kind = CriticKind::kMlp;
    a.obs_dim = c.obs_dim();
    a.num_actions = actions.size();
    a.action_dim = static_cast<int>(actions.features().cols());
    a.hidden = {16, 16};
    return a;
  }
};

TEST(ExperienceCollector, SameSeedsGiveTheSameTransitions) {
  Rig a(4, 0.002), b(4, 0.002);
  ExperienceCollector ca(a.converter, 3, 0.9, 77), cb(b.converter, 3, 0.9, 77);
  for (int k = 0; k < 100; ++k) {
    const CollectedStep& x = ca.step(*a.online, 0.3);
    const CollectedStep& y = cb.step(*b.online, 0.3);
    ASSERT_EQ(x.size, y.size) << "step " << k;
    for (int j = 0; j < x.size; ++j) {
      EXPECT_EQ(x.action[j], y.action[j]);
      EXPECT_EQ(x.reward[j], y.reward[j]);
      EXPECT_EQ(x.obs.col(j), y.obs.col(j));
    }
  }
  EXPECT_EQ(ca.env_steps(), 400u);
}

// One-step transitions: every lane emits one per step, from the observation it acted on to the
// one the step produced, with the action it took.
TEST(ExperienceCollector, OneStepTransitionsFollowTheEnvironment) {
  Rig r(3, 1.0);
  ExperienceCollector c(r.converter, 1, 0.9, 5);
  for (int k = 0; k < 20; ++k) {
    const Matrix before = r.converter.last().obs;
    const CollectedStep& s = c.step(*r.online, 0.5);
    ASSERT_EQ(s.size, 3);
    for (int j = 0; j < s.size; ++j) {
      const int lane = s.lane[j];
      EXPECT_EQ(lane, j);
      EXPECT_EQ(s.obs.col(j), before.col(lane));
      EXPECT_EQ(s.next_obs.col(j), r.converter.last().final_obs.col(lane));
      EXPECT_EQ(s.action[j], c.last_actions()[lane]);
      EXPECT_FLOAT_EQ(s.discount[j], 0.9f);
      EXPECT_EQ(s.reward[j], r.converter.last().reward[lane]);
    }
  }
}

// A time limit flushes each lane's n-step window with the truncated flag, shorter discounts and
// no terminated flag.
TEST(ExperienceCollector, TruncationFlushesTheWindowWithItsFlag) {
  Rig r(2, 0.001);  // 20 agent steps
  ExperienceCollector c(r.converter, 3, 0.5, 5);
  int truncated = 0, total = 0;
  for (int k = 0; k < 20; ++k) {
    const CollectedStep& s = c.step(*r.online, 0.0);
    total += s.size;
    for (int j = 0; j < s.size; ++j) {
      EXPECT_FALSE(s.terminated[j]);
      if (s.truncated[j]) ++truncated;
      EXPECT_GT(s.discount[j], 0.0f);
    }
  }
  EXPECT_EQ(c.episodes(), 2u);
  EXPECT_EQ(truncated, 2 * 3);  // the whole window of each lane
  EXPECT_EQ(total, 2 * 20);     // every step of both episodes, once
}

// Epsilon 1 is uniform over the actions (12 of them, 6000 draws: each count within 5 sigma).
TEST(ExperienceCollector, EpsilonOneIsUniform) {
  Rig r(6, 10.0);
  ExperienceCollector c(r.converter, 1, 0.9, 9);
  std::vector<int> count(r.actions.size(), 0);
  for (int k = 0; k < 1000; ++k) {
    c.step(*r.online, 1.0);
    for (std::int32_t a : c.last_actions()) ++count[a];
  }
  const double n = 6000.0, p = 1.0 / r.actions.size(), sigma = std::sqrt(n * p * (1 - p));
  for (int a = 0; a < r.actions.size(); ++a) EXPECT_NEAR(count[a], n * p, 5 * sigma) << a;
}

// The batched initial priorities equal |Q(s,a) - (r + discount max Q_target(s'))| computed
// transition by transition.
TEST(ExperienceCollector, BatchedPrioritiesMatchOneByOne) {
  Rig r(4, 0.002);
  ExperienceCollector c(r.converter, 2, 0.9, 5);
  std::vector<float> p;
  Matrix q, qn;
  for (int k = 0; k < 30; ++k) {
    const CollectedStep& s = c.step(*r.online, 0.5);
    c.initial_priorities(*r.online, *r.target, p);
    ASSERT_EQ(static_cast<int>(p.size()), s.size);
    for (int j = 0; j < s.size; ++j) {
      r.online->q_all(s.obs.col(j), q);
      r.target->q_all(s.next_obs.col(j), qn);
      const float y = s.reward[j] + s.discount[j] * qn.col(0).maxCoeff();
      EXPECT_NEAR(p[j], std::abs(q(s.action[j], 0) - y), 1e-5f);
    }
  }
}

}  // namespace
}  // namespace buckrl::rl
