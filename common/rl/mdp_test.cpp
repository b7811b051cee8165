#include "rl/mdp.hpp"

#include <gtest/gtest.h>

#include "rl/converter_env.hpp"

namespace buckrl::rl {
namespace {

TEST(ActionSpace, CarrierFormulaMapsPairsToDuties) {
  ActionConfig c;
  c.mode = ActionConfig::Mode::kCarrier;
  c.xi = {0.5, 0.25, -1.0, 2.0};
  c.zeta = {1.0, 2.0};
  c.modulation = 0.5;
  ActionSpace s(c);
  ASSERT_EQ(s.size(), 8);
  // d = clamp(1/2 + (m - xi) / zeta, 0, 1)
  EXPECT_DOUBLE_EQ(s.duty(0), 0.5);
  EXPECT_DOUBLE_EQ(s.duty(1), 0.75);
  EXPECT_DOUBLE_EQ(s.duty(2), 1.0);  // saturates
  EXPECT_DOUBLE_EQ(s.duty(3), 0.0);
  EXPECT_DOUBLE_EQ(s.duty(5), 0.625);
  EXPECT_FLOAT_EQ(s.features()(5, 0), 0.25f);
  EXPECT_FLOAT_EQ(s.features()(5, 1), 2.0f);
}

TEST(ActionSpace, DefaultsReachSaturationAndFineSteps) {
  ActionSpace paper(ActionConfig::paper_carrier());
  double lo = 1, hi = 0, finest = 1;
  for (int a = 0; a < paper.size(); ++a) {
    lo = std::min(lo, paper.duty(a));
    hi = std::max(hi, paper.duty(a));
    for (int b = 0; b < a; ++b)
      if (paper.duty(a) != paper.duty(b) && std::abs(paper.duty(a) - 0.5) < 0.1)
        finest = std::min(finest, std::abs(paper.duty(a) - paper.duty(b)));
  }
  EXPECT_EQ(lo, 0.0);
  EXPECT_EQ(hi, 1.0);
  EXPECT_LE(finest, 0.011);
  ActionSpace authors(ActionConfig::authors_duties());
  EXPECT_EQ(authors.size(), 12);
  EXPECT_DOUBLE_EQ(authors.duty(0), 0.44);
  EXPECT_DOUBLE_EQ(authors.duty(11), 0.55);
  EXPECT_EQ(authors.nearest(0.503), 6);
}

TEST(Reward, EquationTwelveWithFloor) {
  RewardConfig c;  // alpha 1e-2, beta 1e-3, eps 0.5 V, floor 0.01 V
  EXPECT_DOUBLE_EQ(reward(c, 10.0), -0.1);
  EXPECT_DOUBLE_EQ(reward(c, -2.0), -0.02);
  EXPECT_DOUBLE_EQ(reward(c, 0.2), 1e-3 / 0.2);
  EXPECT_DOUBLE_EQ(reward(c, 0.0), 1e-3 / 0.01);  // floored, finite
  EXPECT_DOUBLE_EQ(reward(c, -0.001), 0.1);
}

TEST(ConverterEnv, DutyChangePenaltyIsChargedPerUnitOfChange) {
  EnvConfig e;
  e.num_envs = 1;
  e.start_rest_prob = 0.0;
  ActionSpace actions(ActionConfig::authors_duties());  // 0.44 .. 0.55
  RewardConfig plain, penalized;
  penalized.duty_change_penalty = 0.5;
  ConverterEnv a(e, {}, plain, actions, {}, {}, 100.0, 3),
      b(e, {}, penalized, actions, {}, {}, 100.0, 3);
  // Episodes started at Vref begin at the steady duty 0.5 (action 6); then 0.52 (action 8).
  a.reset_all();
  b.reset_all();
  a.step({6}, nullptr);
  b.step({6}, nullptr);
  EXPECT_FLOAT_EQ(b.last().reward[0], a.last().reward[0]);  // no change, no charge
  a.step({8}, nullptr);
  b.step({8}, nullptr);
  EXPECT_NEAR(b.last().reward[0], a.last().reward[0] - 0.5 * 0.02, 1e-6);
}

TEST(Observation, PaperFeaturesAreScaledDelaysAndDifferences) {
  ObservationConfig c;
  ObservationBuilder b(c);
  float o[6];
  b.reset({0.0, 99.0, 3.0, 200.0});
  b.observe({0.0, 99.0, 3.0, 200.0}, 50e-6, 0.5, o);
  EXPECT_FLOAT_EQ(o[0], 0.99f);
  EXPECT_FLOAT_EQ(o[2], 0.0f);  // no derivative on the first sample
  b.observe({50e-6, 99.5, 3.0, 200.0}, 50e-6, 0.5, o);
  EXPECT_FLOAT_EQ(o[0], 0.995f);
  EXPECT_FLOAT_EQ(o[1], 0.99f);                  // vo delayed
  EXPECT_NEAR(o[2], (0.5 / 50e-6) / 2e4, 1e-6);  // dvo/dt = 1e4 V/s -> 0.5
  EXPECT_NEAR(o[3], -0.5 / 5.0, 1e-7);           // e / e_scale
  EXPECT_NEAR(o[4], -1.0 / 5.0, 1e-7);           // e delayed
  EXPECT_FLOAT_EQ(o[5], o[2]);                   // de/dt = dvo/dt
}

TEST(ConverterEnv, DeterministicTruncatesAndTerminates) {
  EnvConfig e;
  e.num_envs = 3;
  e.episode_s = 0.001;  // 20 steps
  e.start_rest_prob = 0.0;
  ActionSpace actions(ActionConfig::authors_duties());
  sim::PlantRanges ranges;
  ranges.inductance_h = {1.5e-3, 2.5e-3};
  ConverterEnv a(e, {}, {}, actions, {}, ranges, 100.0, 5),
      b(e, {}, {}, actions, {}, ranges, 100.0, 5);
  a.reset_all();
  b.reset_all();
  std::vector<std::int32_t> act{6, 6, 6};
  std::vector<EpisodeEnd> ended;
  for (int k = 0; k < 19; ++k) {
    a.step(act, &ended);
    b.step(act, nullptr);
    EXPECT_EQ(a.last().obs, b.last().obs);
    EXPECT_EQ(a.last().truncated[0], 0);
  }
  EXPECT_TRUE(ended.empty());
  a.step(act, &ended);
  EXPECT_EQ(ended.size(), 3u);
  EXPECT_EQ(a.last().truncated[1], 1);
  EXPECT_EQ(a.last().terminated[1], 0);
  EXPECT_NE(a.plant(0).plant.inductance_h, a.plant(1).plant.inductance_h);  // seed + lane id

  // Full duty from Vref overshoots past 150 V: terminated with the penalty.
  RewardConfig r;
  ConverterEnv c(e, {}, r, actions, {}, {}, 100.0, 1);
  c.reset_all();
  ActionConfig full;
  full.mode = ActionConfig::Mode::kDuty;
  full.duties = {0.0, 1.0};
  ActionSpace fa(full);
  ConverterEnv d(e, {}, r, fa, {}, {}, 100.0, 1);
  d.reset_all();
  std::vector<std::int32_t> one{1, 1, 1};
  bool terminated = false;
  for (int k = 0; k < 20 && !terminated; ++k) {
    ended.clear();
    d.step(one, &ended);
    terminated = d.last().terminated[0];
    if (terminated) EXPECT_FLOAT_EQ(d.last().reward[0], -float(r.termination_penalty));
  }
  EXPECT_TRUE(terminated);
  ASSERT_FALSE(ended.empty());
  EXPECT_TRUE(ended[0].terminated);
}

}  // namespace
}  // namespace buckrl::rl
