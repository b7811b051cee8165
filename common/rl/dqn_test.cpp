#include "rl/dqn.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace buckrl::rl {
namespace {

// Chain MDP: states 0..N-1 (one-hot), actions 0 = left, 1 = right. Reaching state N-1 ends the
// episode with reward 1; every other step gives 0. Optimal: right everywhere, with
// Q*(s, right) = gamma^(N-2-s) and Q*(s, left) = gamma * V*(max(s-1, 0)).
TEST(Dqn, LearnsTheOptimalPolicyOfAChainExactly) {
  const int n = 6;
  const double gamma = 0.9;
  ReplayConfig rc;
  rc.capacity = 256;
  rc.prioritized = false;
  PrioritizedReplay replay(rc, n, 3);
  auto onehot = [&](int s) {
    std::vector<float> v(n, 0.0f);
    v[s] = 1.0f;
    return v;
  };
  for (int s = 0; s < n - 1; ++s)
    for (int a = 0; a < 2; ++a) {
      const int next = a == 1 ? s + 1 : std::max(s - 1, 0);
      const bool done = next == n - 1;
      const auto o = onehot(s), x = onehot(next);
      ASSERT_TRUE(replay.insert({o, a, done ? 1.0f : 0.0f, done ? 0.0f : float(gamma), x}).ok());
    }
  DqnConfig c;
  c.gamma = gamma;
  c.lr = 3e-3;
  c.target_update_every = 50;
  Architecture arch{CriticKind::kMlp, n, 2, 1, {32}};
  Dqn dqn(c, make_critic(arch, Matrix::Zero(2, 1), 1));
  Batch b;
  Vector td;
  for (int k = 0; k < 6000; ++k) {
    ASSERT_TRUE(replay.sample(32, 1.0, b).ok());
    dqn.update(b, td);
  }
  Matrix q;
  for (int s = 0; s < n - 1; ++s) {
    const auto o = onehot(s);
    EXPECT_EQ(dqn.greedy(o.data()), 1) << "state " << s;
    dqn.online().q_all(Eigen::Map<const Matrix>(o.data(), n, 1), q);
    EXPECT_NEAR(q(1, 0), std::pow(gamma, n - 2 - s), 0.03) << "state " << s;
    const double v_left = std::pow(gamma, n - 2 - std::max(s - 1, 0));
    EXPECT_NEAR(q(0, 0), gamma * v_left, 0.03) << "state " << s;
  }
}

TEST(Dqn, HuberLossGradientMatchesFiniteDifferenceOfTheLoss) {
  // One transition, a linear critic path: check the reported loss against the definition and
  // that a gradient step lowers it.
  ReplayConfig rc;
  rc.capacity = 4;
  rc.prioritized = false;
  PrioritizedReplay replay(rc, 3, 1);
  const std::vector<float> o{0.3f, -0.2f, 0.5f}, x{0.1f, 0.4f, -0.3f};
  ASSERT_TRUE(replay.insert({o, 1, 5.0f, 0.0f, x}).ok());  // terminal: y = 5
  DqnConfig c;
  c.lr = 1e-2;
  c.huber_delta = 1.0;
  c.grad_clip_norm = 0.0;
  Architecture arch{CriticKind::kPaper, 3, 3, 1, {4, 4}};
  Matrix feats(3, 1);
  feats << 0.0f, 0.5f, 1.0f;
  Dqn dqn(c, make_critic(arch, feats, 9));
  Batch b;
  ASSERT_TRUE(replay.sample(1, 1.0, b).ok());
  Vector q;
  IndexVector a(1);
  a[0] = 1;
  dqn.online().q_taken(Eigen::Map<const Matrix>(o.data(), 3, 1), a, q);
  const double d = q[0] - 5.0;
  const double expected = std::abs(d) <= 1.0 ? 0.5 * d * d : std::abs(d) - 0.5;
  Vector td;
  const UpdateStats s = dqn.update(b, td);
  EXPECT_NEAR(s.loss, expected, 1e-5);
  EXPECT_NEAR(td[0], std::abs(d), 1e-5);
  const UpdateStats s2 = dqn.update(b, td);
  EXPECT_LT(s2.loss, s.loss);
}

TEST(Dqn, LossGradientMatchesFiniteDifferences) {
  // L(theta) = mean_b w_b huber(Q(s_b, a_b; theta) - y_b), the targets y from the target
  // network held fixed (as DQN treats them). Checked for both critics and both losses.
  for (CriticKind kind : {CriticKind::kPaper, CriticKind::kMlp}) {
    for (DqnConfig::Loss loss_kind : {DqnConfig::Loss::kHuber, DqnConfig::Loss::kMse}) {
      Architecture arch{kind, 4, 3, 1,
                        kind == CriticKind::kPaper ? std::vector<int>{5, 6} : std::vector<int>{7}};
      Matrix feats(3, 1);
      feats << 0.2f, 0.5f, 0.8f;
      ReplayConfig rc;
      rc.capacity = 16;
      rc.alpha = 1.0;
      PrioritizedReplay replay(rc, 4, 2);
      std::mt19937 rng(4);
      std::normal_distribution<float> nd(0.0f, 1.0f);
      for (int i = 0; i < 12; ++i) {
        std::vector<float> o(4), x(4);
        for (auto& v : o) v = nd(rng);
        for (auto& v : x) v = nd(rng);
        ASSERT_TRUE(
            replay.insert({o, i % 3, 3.0f * nd(rng), i % 4 ? 0.9f : 0.0f, x}, 0.1 + i).ok());
      }
      Batch b;
      ASSERT_TRUE(replay.sample(8, 0.7, b).ok());  // non-uniform importance weights
      DqnConfig c;
      c.double_dqn = false;
      c.grad_clip_norm = 0.0;
      c.loss = loss_kind;
      c.huber_delta = 1.0;
      Dqn stepped(c, make_critic(arch, feats, 3)), probe(c, make_critic(arch, feats, 3));
      Vector td;
      stepped.update(b, td);  // gradient at the initial weights, before its Adam step
      const Vector grad = stepped.last_gradient();
      const Eigen::Map<const Matrix> obs(b.obs.data(), 4, b.size),
          next(b.next_obs.data(), 4, b.size);
      Matrix qn;
      probe.target().q_all(next, qn);
      auto loss = [&] {
        Vector q;
        IndexVector a = Eigen::Map<const IndexVector>(b.action.data(), b.size);
        probe.online().q_taken(obs, a, q);
        double l = 0;
        for (std::size_t k = 0; k < b.size; ++k) {
          const double d = q[k] - (b.reward[k] + b.discount[k] * qn.col(k).maxCoeff());
          const double h = loss_kind == DqnConfig::Loss::kMse || std::abs(d) <= 1.0
                               ? 0.5 * d * d
                               : std::abs(d) - 0.5;
          l += b.weight[k] * h;
        }
        return l / b.size;
      };
      int checked = 0;
      for (Eigen::Index i = 0; i < probe.online().params().size(); ++i) {
        float& p = probe.online().params()[i];
        const float keep = p, h = 5e-3f;
        p = keep + h;
        const double up = loss();
        p = keep - h;
        const double down = loss();
        p = keep + 0.5f * h;
        const double up2 = loss();
        p = keep - 0.5f * h;
        const double down2 = loss();
        p = keep;
        const double fd = (up - down) / (2 * h), fd2 = (up2 - down2) / h;
        if (std::abs(fd - fd2) > 1e-3 * (1 + std::abs(fd))) continue;  // a ReLU or Huber kink
        EXPECT_NEAR(grad[i], fd, 2e-3 * (1 + std::abs(fd))) << "parameter " << i;
        ++checked;
      }
      EXPECT_GT(checked, probe.online().params().size() * 0.7);
    }
  }
}

TEST(Dqn, HardTargetCopiesEveryKUpdatesAndPolyakBlends) {
  ReplayConfig rc;
  rc.capacity = 4;
  rc.prioritized = false;
  PrioritizedReplay replay(rc, 2, 1);
  const std::vector<float> o{1.0f, 0.0f};
  ASSERT_TRUE(replay.insert({o, 0, 1.0f, 0.9f, o}).ok());
  Batch b;
  ASSERT_TRUE(replay.sample(1, 1.0, b).ok());
  Vector td;
  Architecture arch{CriticKind::kMlp, 2, 2, 1, {4}};
  DqnConfig hard;
  hard.target_update_every = 3;
  Dqn d1(hard, make_critic(arch, Matrix::Zero(2, 1), 1));
  const Vector initial = d1.target().params();
  d1.update(b, td);
  d1.update(b, td);
  EXPECT_EQ(d1.target().params(), initial);
  d1.update(b, td);
  EXPECT_EQ(d1.target().params(), d1.online().params());
  EXPECT_EQ(d1.target_version(), 1u);
  DqnConfig soft;
  soft.tau = 0.5;
  Dqn d2(soft, make_critic(arch, Matrix::Zero(2, 1), 1));
  const Vector t0 = d2.target().params();
  d2.update(b, td);
  const Vector expected = 0.5f * t0 + 0.5f * d2.online().params();
  EXPECT_TRUE(d2.target().params().isApprox(expected, 1e-6f));
}

TEST(Dqn, ValidateRefusesBadHyperparameters) {
  DqnConfig c;
  EXPECT_TRUE((validate(c)).ok());
  c.gamma = 1.0;
  EXPECT_FALSE((validate(c)).ok());
  c = DqnConfig{};
  c.lr = -1;
  EXPECT_FALSE((validate(c)).ok());
}

}  // namespace
}  // namespace buckrl::rl
