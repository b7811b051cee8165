#include "rl/policy.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <vector>

namespace buckrl::rl {
namespace {

constexpr double kPeriod = 50e-6;  // 20 kHz

std::unique_ptr<Critic> critic(int obs_dim, int actions, std::uint64_t seed) {
  Architecture a;
  a.kind = CriticKind::kMlp;
  a.obs_dim = obs_dim;
  a.num_actions = actions;
  a.hidden = {16};
  return make_critic(a, Matrix::Zero(actions, 1), seed);
}

// A short made-up trajectory around Vref, the same for every run.
std::vector<control::Measurement> trajectory(int n) {
  std::vector<control::Measurement> m(n);
  for (int k = 0; k < n; ++k)
    m[k] = {k * kPeriod, 100.0 + 3.0 * std::sin(0.3 * k), 3.0 + std::cos(0.2 * k), 200.0};
  return m;
}

TEST(DqnPolicy, HeldActionGivesItsDutyAndHoldsItBetweenAgentSteps) {
  const ObservationConfig obs;
  const ActionConfig act = ActionConfig::paper_carrier();  // constant signal: fixed duties
  const ActionSpace space(act);
  for (int a : {0, 4, space.size() - 1}) {
    DqnPolicy p(obs, act, 1, kPeriod, critic(6, space.size(), 1));
    p.hold_action(a);
    p.reset();
    for (const auto& m : trajectory(20)) EXPECT_DOUBLE_EQ(p.update(m), space.duty(a)) << a;
  }
}

TEST(DqnPolicy, ActsGreedilyOnTheObservationOncePerAgentStep) {
  const ObservationConfig obs;
  const ActionConfig act = ActionConfig::paper_carrier();
  const ActionSpace space(act);
  constexpr int kPeriodsPerStep = 3;
  auto net = critic(6, space.size(), 7);
  auto reference = net->clone();
  DqnPolicy p(obs, act, kPeriodsPerStep, kPeriod, std::move(net));
  p.reset();
  // The same arithmetic by hand: observe every third period, argmax, hold.
  ObservationBuilder b(obs);
  Matrix o(6, 1), q;
  double duty = 0.0;
  int distinct = 0;
  double last = -1.0;
  const auto traj = trajectory(60);
  for (std::size_t k = 0; k < traj.size(); ++k) {
    if (k == 0) b.reset(traj[0]);
    if (k % kPeriodsPerStep == 0) {
      b.observe(traj[k], kPeriodsPerStep * kPeriod, duty, o.data());
      reference->q_all(o, q);
      Eigen::Index best;
      q.col(0).maxCoeff(&best);
      duty = space.duty(static_cast<int>(best));
    }
    const double got = p.update(traj[k]);
    ASSERT_DOUBLE_EQ(got, duty) << "period " << k;
    if (k % kPeriodsPerStep != 0) {
      EXPECT_EQ(got, last) << "changed between agent steps";
    }
    distinct += got != last;
    last = got;
  }
  EXPECT_GT(distinct, 1);  // the trajectory is varied enough to change the action
}

TEST(DqnPolicy, ResetRepeatsARunExactly) {
  const ObservationConfig obs;
  const ActionConfig act = ActionConfig::paper_carrier();
  DqnPolicy p(obs, act, 2, kPeriod, critic(6, ActionSpace(act).size(), 3));
  std::vector<double> first, second;
  p.reset();
  for (const auto& m : trajectory(40)) first.push_back(p.update(m));
  p.reset();
  for (const auto& m : trajectory(40)) second.push_back(p.update(m));
  EXPECT_EQ(first, second);
}

TEST(DqnPolicy, RefusesMismatchedCriticsAndBadSettings) {
  const ObservationConfig obs;
  const ActionConfig act = ActionConfig::paper_carrier();
  const int n = ActionSpace(act).size();
  EXPECT_THROW(DqnPolicy(obs, act, 1, kPeriod, critic(5, n, 1)), std::invalid_argument);
  EXPECT_THROW(DqnPolicy(obs, act, 1, kPeriod, critic(6, n + 1, 1)), std::invalid_argument);
  EXPECT_THROW(DqnPolicy(obs, act, 0, kPeriod, critic(6, n, 1)), std::invalid_argument);
  DqnPolicy p(obs, act, 1, kPeriod, critic(6, n, 1));
  EXPECT_THROW(p.hold_action(n), std::out_of_range);
  EXPECT_THROW(p.hold_action(-2), std::out_of_range);
  EXPECT_NO_THROW(p.hold_action(-1));  // back to greedy
}

}  // namespace
}  // namespace buckrl::rl
