#include "rl/critic.hpp"

#include <gtest/gtest.h>

#include <random>

namespace buckrl::rl {
namespace {

Matrix random_matrix(int r, int c, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<float> n(0.0f, 1.0f);
  Matrix m(r, c);
  for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = n(rng);
  return m;
}

struct Case {
  const char* name;
  Architecture arch;
};

void PrintTo(const Case& c, std::ostream* os) { *os << c.name; }

class EachCritic : public ::testing::TestWithParam<Case> {};

std::unique_ptr<Critic> build(const Architecture& a) {
  return make_critic(a, random_matrix(a.num_actions, a.action_dim, 5), 42);
}

TEST_P(EachCritic, QAllAgreesWithQTaken) {
  const Architecture a = GetParam().arch;
  auto c = build(a);
  const Matrix obs = random_matrix(a.obs_dim, 7, 1);
  Matrix all;
  c->q_all(obs, all);
  ASSERT_EQ(all.rows(), a.num_actions);
  ASSERT_EQ(all.cols(), 7);
  for (int act = 0; act < a.num_actions; ++act) {
    IndexVector acts = IndexVector::Constant(7, act);
    Vector q;
    c->q_taken(obs, acts, q);
    for (int b = 0; b < 7; ++b) EXPECT_NEAR(q[b], all(act, b), 1e-5f);
  }
}

TEST_P(EachCritic, GradientMatchesFiniteDifferences) {
  const Architecture a = GetParam().arch;
  auto c = build(a);
  const int batch = 5;
  const Matrix obs = random_matrix(a.obs_dim, batch, 2);
  IndexVector acts(batch);
  for (int b = 0; b < batch; ++b) acts[b] = b % a.num_actions;
  const Vector dq = random_matrix(batch, 1, 3);  // L = sum_b dq_b q_b
  Vector q, grad;
  c->q_taken(obs, acts, q);
  c->backward(dq, grad);
  ASSERT_EQ(grad.size(), c->params().size());
  auto loss = [&] {
    Vector qq;
    c->q_taken(obs, acts, qq);
    return static_cast<double>(dq.dot(qq));
  };
  std::mt19937_64 rng(7);
  int checked = 0;
  double worst = 0;
  for (Eigen::Index i = 0; i < c->params().size(); ++i) {
    const float keep = c->params()[i];
    const float h = 1e-2f;
    c->params()[i] = keep + h;
    const double up = loss();
    c->params()[i] = keep - h;
    const double down = loss();
    c->params()[i] = keep;
    const double fd = (up - down) / (2.0 * h);
    // ReLU kinks make FD wrong where a pre-activation crosses 0 within +-h: skip those rare
    // parameters by comparing only where the loss is locally smooth (three-point agreement).
    c->params()[i] = keep + 0.5f * h;
    const double up_half = loss();
    c->params()[i] = keep - 0.5f * h;
    const double down_half = loss();
    c->params()[i] = keep;
    const double fd_half = (up_half - down_half) / h;
    if (std::abs(fd - fd_half) > 1e-3 * (1 + std::abs(fd))) continue;
    worst = std::max(worst, std::abs(fd - grad[i]) / (1e-3 + std::abs(fd)));
    EXPECT_NEAR(grad[i], fd, 2e-3 * (1 + std::abs(fd))) << "parameter " << i;
    ++checked;
  }
  EXPECT_GT(checked, c->params().size() * 0.8) << "too few smooth parameters were checked";
}

TEST_P(EachCritic, CloneIsIndependentAndDeterministic) {
  const Architecture a = GetParam().arch;
  auto c1 = build(a), c2 = build(a);
  EXPECT_EQ(c1->params(), c2->params());  // same seed, same weights
  auto k = c1->clone();
  k->params()[0] += 1.0f;
  EXPECT_NE(k->params()[0], c1->params()[0]);
}

INSTANTIATE_TEST_SUITE_P(
    Critics, EachCritic,
    ::testing::Values(Case{"paper", {CriticKind::kPaper, 6, 12, 2, {4, 8}}},
                      Case{"paper_duty", {CriticKind::kPaper, 8, 5, 1, {6, 3}}},
                      Case{"mlp", {CriticKind::kMlp, 6, 12, 1, {16, 16}}},
                      Case{"mlp_deep", {CriticKind::kMlp, 4, 3, 1, {8, 8, 8}}}),
    [](const auto& info) { return std::string(info.param.name); });

TEST(Architecture, ValidateRefusesNonsense) {
  Architecture a{CriticKind::kPaper, 6, 12, 1, {4}};
  EXPECT_FALSE((a.validate()).ok());
  a.hidden = {4, 8};
  EXPECT_TRUE((a.validate()).ok());
  a.num_actions = 1;
  EXPECT_FALSE((a.validate()).ok());
  EXPECT_THROW(make_critic({CriticKind::kPaper, 6, 12, 2, {4, 8}}, Matrix::Zero(3, 2), 1),
               std::invalid_argument);
}

}  // namespace
}  // namespace buckrl::rl
