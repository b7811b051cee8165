#include "rl/mdp.hpp"

#include <gtest/gtest.h>

#include <functional>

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

// The training environment runs the controller's platform too: a one-period delay applies
// the previous duty first, the observation is what the ADC read, and all zero is the ideal env.
TEST(ConverterEnv, ADelayedPlatformAppliesTheCommittedDutyFirst) {
  EnvConfig e;
  e.num_envs = 1;
  e.start_rest_prob = 1.0;  // from 0 V: with duty 0 nothing moves
  ActionSpace actions(ActionConfig::authors_duties());
  sim::PlatformConfig delayed;
  delayed.delay_periods = 1.0;
  ConverterEnv ideal(e, {}, {}, actions, {}, {}, 100.0, 3),
      late(e, {}, {}, actions, {}, {}, 100.0, 3, delayed);
  ideal.reset_all();
  late.reset_all();
  ideal.step({6}, nullptr);
  late.step({6}, nullptr);
  EXPECT_GT(ideal.last().obs(0, 0), 0.0f);  // vo / 100 V rose at duty 0.5
  EXPECT_EQ(late.last().obs(0, 0), 0.0f);   // the register still held 0
  late.step({6}, nullptr);
  EXPECT_GT(late.last().obs(0, 0), 0.0f);  // now 0.5 applies
}

// [randomize] draws each episode's platform and parasitics: a lane's delay and ESR change from
// episode to episode within their ranges, and its noise stream is new each episode.
TEST(ConverterEnv, EachEpisodeDrawsItsPlatformAndParasitics) {
  EnvConfig e;
  e.num_envs = 2;
  e.episode_s = 5e-4;  // 10 steps per episode: many episodes
  ActionSpace actions(ActionConfig::authors_duties());
  sim::PlantRanges r;
  r.p_cpl_w = {300.0, 300.0};
  r.capacitor_esr_ohm = sim::Range{0.02, 0.2};
  r.platform.delay_periods = sim::Range{0.0, 1.0};
  r.platform.il.filter_hz = sim::Range{1e3, 1e4};
  sim::PlatformConfig noisy;
  noisy.vo.noise_rms = 0.1;
  ConverterEnv env(e, {}, {}, actions, {}, r, 100.0, 3, noisy);
  env.reset_all();
  std::vector<double> delays, esrs;
  std::vector<std::uint64_t> seeds;
  for (int k = 0; k < 60; ++k) {
    std::vector<EpisodeEnd> ended;
    env.step({6, 6}, &ended);
    if (ended.empty()) continue;
    delays.push_back(env.plant(0).platform.delay_periods);
    esrs.push_back(env.plant(0).plant.capacitor_esr_ohm);
    seeds.push_back(env.plant(0).platform.seed);
  }
  ASSERT_GE(delays.size(), 4u);
  for (std::size_t k = 0; k < delays.size(); ++k) {
    EXPECT_GE(delays[k], 0.0);
    EXPECT_LE(delays[k], 1.0);
    EXPECT_GE(esrs[k], 0.02);
    EXPECT_LE(esrs[k], 0.2);
    EXPECT_GE(env.plant(0).platform.il.filter_hz, 1e3);
    EXPECT_LE(env.plant(0).platform.il.filter_hz, 1e4);
    EXPECT_EQ(env.plant(0).platform.vo.noise_rms, 0.1);  // not randomized: the nominal's
    if (k > 0) {
      EXPECT_NE(delays[k], delays[k - 1]);
      EXPECT_EQ(seeds[k], seeds[k - 1] + 2);  // seed + N x episode, N = 2 lanes
    }
  }
}

TEST(ConverterEnv, TheObservationIsWhatTheAdcRead) {
  EnvConfig e;
  e.num_envs = 2;
  e.start_rest_prob = 0.0;
  ActionSpace actions(ActionConfig::authors_duties());
  sim::PlatformConfig coarse;
  coarse.vo = {4, 0.0, 160.0};  // 10 V per LSB: vo / 100 V reads in steps of 0.1
  ConverterEnv env(e, {}, {}, actions, {}, {}, 100.0, 3, coarse);
  env.reset_all();
  for (int k = 0; k < 5; ++k) {
    env.step({6, 7}, nullptr);
    for (int i = 0; i < 2; ++i) {
      const float vo = env.last().obs(0, i);
      EXPECT_NEAR(vo * 10.0f, std::round(vo * 10.0f), 1e-4f) << vo;
    }
  }
}

// A vo anti-alias filter far below the loop (10 Hz: tau 16 ms) holds the observed voltage
// near where the episode started while the true output, driven off by a full-on duty, moves.
TEST(ConverterEnv, TheObservationIsWhatTheAntiAliasFilterPassed) {
  EnvConfig e;
  e.num_envs = 1;
  e.start_rest_prob = 0.0;
  ActionSpace actions(ActionConfig::authors_duties());
  sim::PlatformConfig slow;
  slow.vo.filter_hz = 10.0;
  ConverterEnv raw(e, {}, {}, actions, {}, {}, 100.0, 3),
      filtered(e, {}, {}, actions, {}, {}, 100.0, 3, slow);
  raw.reset_all();
  filtered.reset_all();
  const int full_on = actions.nearest(1.0);
  for (int k = 0; k < 5; ++k) {
    raw.step({full_on}, nullptr);
    filtered.step({full_on}, nullptr);
  }
  const float moved = std::fabs(raw.last().obs(0, 0) - 1.0f);
  EXPECT_GT(moved, 0.01f);  // the output rose by more than 1 V
  EXPECT_LT(std::fabs(filtered.last().obs(0, 0) - 1.0f), 0.05f * moved);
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
    if (terminated) {
      EXPECT_FLOAT_EQ(d.last().reward[0], -float(r.termination_penalty));
    }
  }
  EXPECT_TRUE(terminated);
  ASSERT_FALSE(ended.empty());
  EXPECT_TRUE(ended[0].terminated);
}

ActionConfig feedback_carrier() {
  ActionConfig c = ActionConfig::paper_carrier();
  c.signal = ActionConfig::Signal::kFeedback;
  c.xi = {-1.0, 0.5, 2.0};
  c.zeta = {1.0};
  return c;
}

TEST(Modulator, ConstantSignalIsTheFixedLevel) {
  ActionConfig c = ActionConfig::paper_carrier();
  Modulator m(c, 100.0);
  m.reset(80.0);
  EXPECT_DOUBLE_EQ(m.level(80.0, 50e-6), 0.5);
  EXPECT_DOUBLE_EQ(m.level(120.0, 50e-6), 0.5);
  const ActionSpace s(c);
  EXPECT_FALSE(s.feedback());
  for (int a = 0; a < s.size(); ++a) EXPECT_DOUBLE_EQ(s.duty(a, 0.5), s.duty(a));
}

TEST(Modulator, FeedbackIsProportionalDerivativeAndBandedIntegral) {
  ActionConfig c = feedback_carrier();
  c.kp_per_v = 0.02;
  c.kd_s_per_v = 1e-5;
  c.ki_per_v_s = 10.0;
  c.integral_band_v = 1.0;
  c.integral_limit = 0.1;
  const double dt = 50e-6;
  Modulator m(c, 100.0);
  m.reset(100.0);
  EXPECT_DOUBLE_EQ(m.level(100.0, dt), 0.5);  // no error, no change
  // e = +0.5 V after a 0.5 V rise in one step: P 0.01, D 1e-5 * 1e4 = 0.1, I 10 * 0.5 * dt.
  EXPECT_NEAR(m.level(100.5, dt), 0.5 - (0.01 + 0.1 + 10.0 * 0.5 * dt), 1e-12);
  // Outside the band the integral holds: e = 3 V, de/dt = 2.5 V / dt.
  EXPECT_NEAR(m.level(103.0, dt), 0.5 - (0.06 + 1e-5 * 2.5 / dt + 10.0 * 0.5 * dt), 1e-12);
  // A long negative error inside the band winds the integral up to its limit and no further.
  m.reset(99.5);
  double level = 0.0;
  for (int k = 0; k < 100000; ++k) level = m.level(99.5, dt);
  EXPECT_NEAR(level, 0.5 + 0.01 + 0.1, 1e-12);
  // A carrier action is then a law of the level: d = clamp(1/2 + (m - xi) / zeta, 0, 1).
  const ActionSpace s(c);
  EXPECT_TRUE(s.feedback());
  EXPECT_DOUBLE_EQ(s.duty(1, 0.61), 0.61);
  EXPECT_DOUBLE_EQ(s.duty(0, 0.61), 1.0);
  EXPECT_DOUBLE_EQ(s.duty(2, 0.61), 0.0);
}

TEST(ConverterEnv, FeedbackCarrierHoldsVrefWithoutOffsetWhereAFixedDutyDrifts) {
  // Vin 180 V needs d = 0.556; the law's integral must supply what the level 0.5 lacks.
  EnvConfig e;
  e.num_envs = 1;
  e.start_rest_prob = 0.0;
  e.episode_s = 1.0;
  e.load_steps_per_episode = 0;
  sim::PlantParams nominal;
  nominal.vin_v = 180.0;
  sim::PlantRanges fixed;
  fixed.vin_v = {180.0, 180.0};
  fixed.p_cpl_w = {600.0, 600.0};
  const ActionSpace law(feedback_carrier());
  ConverterEnv env(e, {}, {}, law, nominal, fixed, 100.0, 1);
  env.reset_all();
  double vo = 0.0;
  for (int k = 0; k < 2000; ++k) {  // 0.1 s of the linear law (action 1)
    env.step({1}, nullptr);
    ASSERT_EQ(env.last().terminated[0], 0) << "step " << k;
    vo = env.last().obs(0, 0) * 100.0;  // vo / vo_scale
  }
  EXPECT_NEAR(vo, 100.0, 0.05);

  ActionConfig constant = feedback_carrier();
  constant.signal = ActionConfig::Signal::kConstant;  // action 1 is then d = 0.5 for ever
  const ActionSpace fixed_duty(constant);
  ConverterEnv drift(e, {}, {}, fixed_duty, nominal, fixed, 100.0, 1);
  drift.reset_all();
  bool left = false;
  for (int k = 0; k < 2000 && !left; ++k) {
    drift.step({1}, nullptr);
    left =
        drift.last().terminated[0] != 0 || std::abs(drift.last().obs(0, 0) * 100.0 - 100.0) > 5.0;
  }
  EXPECT_TRUE(left);
}

ActionConfig cascade_law(double band_v, bool at_startup) {
  ActionConfig c;
  c.mode = ActionConfig::Mode::kCarrier;
  c.signal = ActionConfig::Signal::kCascade;
  c.xi = {-1.0, 0.5, 2.0};
  c.zeta = {1.0};
  c.cascade.kvp = 0.86;
  c.cascade.kvi = 640.0;
  c.cascade.kcp = 0.26;
  c.cascade.kci = 560.0;
  c.law_band_v = band_v;
  c.law_at_startup = at_startup;
  return c;
}

// Holding the law action is the double-loop PI itself, period by period.
TEST(Modulator, CascadeLawActionIsThePiExactly) {
  const ActionConfig c = cascade_law(0.0, false);
  const ActionSpace s(c);
  Modulator m(c, 100.0, 50e-6);
  control::PiConfig p = c.cascade;
  p.vref_v = 100.0;
  p.sample_period_s = 50e-6;
  control::DoubleLoopPi pi(p);
  m.reset(0.0);
  pi.reset();
  for (int k = 0; k < 200; ++k) {
    const control::Measurement x{k * 50e-6, 0.5 * k, 0.1 * k, 200.0};
    const double law = m.finish(s.duty(1, m.level(x, 50e-6)), x);
    EXPECT_NEAR(law, pi.update(x), 1e-12) << "period " << k;
  }
}

// Full on and full off run the PI's current loop pinned at its clamps: within the current
// limit, and the law takes over from the sampled iL.
TEST(Modulator, CascadeOverridesPinTheCurrentLoopAtItsClamps) {
  const ActionConfig c = cascade_law(0.0, false);
  const ActionSpace s(c);
  Modulator m(c, 100.0, 50e-6);
  m.reset(100.0);
  const control::Measurement low{0.0, 95.0, 19.9, 200.0};  // 5 V low, iL near the 20 A clamp
  const double law = m.level(low, 50e-6);
  const double on = m.finish(s.duty(0, law), low);
  // iref pinned at 20 A: a 0.1 A error asks for little duty, far from full on.
  EXPECT_LT(on, 0.6);
  const control::Measurement high{50e-6, 105.0, 0.0, 200.0};
  const double off = m.finish(s.duty(2, m.level(high, 50e-6)), high);
  EXPECT_GE(off, 0.0);
  EXPECT_LT(off, 0.55);  // iref pinned at 0 A with iL at 0: about the duty that holds it
}

TEST(Modulator, CascadeBandAndStartUpKeepTheLaw) {
  const ActionConfig c = cascade_law(1.0, true);
  const ActionSpace s(c);
  Modulator m(c, 100.0, 50e-6);
  m.reset(0.0);
  // Start-up: every action is the law until vo first reaches Vref, even 50 V low.
  control::Measurement x{0.0, 50.0, 10.0, 200.0};
  double law = m.level(x, 50e-6);
  EXPECT_EQ(m.finish(s.duty(2, law), x), law);
  x = {50e-6, 100.2, 3.0, 200.0};  // reaches Vref: regulated from now on
  law = m.level(x, 50e-6);
  EXPECT_EQ(m.finish(s.duty(0, law), x), law);  // inside the 1 V band: still the law
  x = {100e-6, 96.0, 3.0, 200.0};               // a 4 V dip: the policy's full off applies
  law = m.level(x, 50e-6);
  EXPECT_NE(m.finish(s.duty(2, law), x), law);
}

// With cascade_capacitance_f the law takes over after an override at the load current it
// estimates from the last two samples, not at the iL the override built up.
TEST(Modulator, CascadeResumesAtTheEstimatedLoadCurrent) {
  ActionConfig c = cascade_law(0.0, false);
  c.cascade_capacitance_f = 150e-6;
  const ActionSpace s(c);
  Modulator m(c, 100.0, 50e-6);
  control::PiConfig p = c.cascade;
  p.vref_v = 100.0;
  p.sample_period_s = 50e-6;
  m.reset(100.0);
  const control::Measurement dip{0.0, 96.0, 5.0, 200.0};
  m.finish(s.duty(0, m.level(dip, 50e-6)), dip);  // full on for one period
  // iL ramped 5 -> 6 A and vo still fell 0.2 V: the capacitor gave 150 uF * 0.2 V / 50 us =
  // 0.6 A on top of the 5.5 A average, so the load drew 6.1 A.
  const control::Measurement next{50e-6, 95.8, 6.0, 200.0};
  const double io_a = 5.5 + 150e-6 * 0.2 / 50e-6;
  const double law = m.finish(s.duty(1, m.level(next, 50e-6)), next);
  // The PI resumed with iref = io + its one-period integral step; its duty follows from that.
  const double ev = 100.0 - 95.8;
  const double iref = io_a + p.kvi * ev * 50e-6;
  EXPECT_GT(law, 0.0);
  EXPECT_LT(law, 1.0);
  control::DoubleLoopPi pi(p);
  pi.reset();
  pi.update_pinned(dip, 1e9);  // the same current-loop state as the modulator's PI
  pi.resume_at(io_a);
  EXPECT_NEAR(pi.update(next), law, 1e-12);
  EXPECT_NEAR(pi.current_reference_a(), iref, 1e-9);
  // Resuming at the sampled iL instead would give another duty.
  control::DoubleLoopPi at_il(p);
  at_il.reset();
  at_il.update_pinned(dip, 1e9);
  EXPECT_GT(std::abs(at_il.update(next) - law), 1e-3);
}

// With override_toward_vref, full on above Vref and full off below it are the law.
TEST(Modulator, CascadeOverridesOnlyTowardVref) {
  ActionConfig c = cascade_law(1.0, false);
  c.override_toward_vref = true;
  const ActionSpace s(c);
  const auto applies = [&](int action, double vo_v, double il_a) {
    Modulator m(c, 100.0, 50e-6);
    m.reset(vo_v);
    const control::Measurement x{0.0, vo_v, il_a, 200.0};
    const double law = m.level(x, 50e-6);
    return m.finish(s.duty(action, law), x) != law;
  };
  // From reset the law asks 0.12 at 96 V and 3 A, full on about 1 and full off 0; at 104 V
  // and 3 A the law asks 0 and full on 1. (Full off 4 V high is the law itself from reset.)
  EXPECT_TRUE(applies(0, 96.0, 3.0));    // full on 4 V low: applies
  EXPECT_FALSE(applies(2, 96.0, 3.0));   // full off 4 V low: the law
  EXPECT_FALSE(applies(0, 104.0, 3.0));  // full on 4 V high: the law
  c.override_toward_vref = false;
  EXPECT_TRUE(applies(2, 96.0, 3.0));
  EXPECT_TRUE(applies(0, 104.0, 3.0));
}

// With override_once_per_excursion the policy has one override per excursion: once the law has
// run outside the band, every action is the law until vo has been back in the band.
TEST(Modulator, CascadeOverridesOncePerExcursion) {
  for (const bool once : {true, false}) {
    ActionConfig c = cascade_law(1.0, false);
    c.override_once_per_excursion = once;
    const ActionSpace s(c);
    Modulator m(c, 100.0, 50e-6);
    m.reset(100.0);
    int k = 0;
    const auto applies = [&](int action, double vo_v) {
      // iL above what the law asks keeps its duty off the clamps, so full on differs from it.
      const control::Measurement x{50e-6 * k++, vo_v, 15.0, 200.0};
      m.finish(s.duty(action, m.level(x, 50e-6)), x);
      return m.overrode();
    };
    EXPECT_TRUE(applies(0, 96.0));       // full on 4 V low: the excursion is the policy's
    EXPECT_TRUE(applies(0, 96.5));       // and stays so while it goes on overriding
    EXPECT_FALSE(applies(1, 97.0));      // it hands back to the law
    EXPECT_EQ(applies(0, 97.5), !once);  // a second full on in the same excursion
    EXPECT_EQ(applies(0, 98.0), !once);
    EXPECT_FALSE(applies(0, 100.5));  // back in the band: the excursion is over
    // The next excursion is the policy's again (without the rule the overrides above wound the
    // law up to full on, which is then the law itself).
    if (once) {
      EXPECT_TRUE(applies(0, 96.0));
    }
  }
  ActionConfig bad = cascade_law(0.0, false);
  bad.override_once_per_excursion = true;  // no band: an excursion would never end
  EXPECT_NE(validate(bad).message().find("override_once_per_excursion"), std::string::npos);
}

// With law_settle_s the start-up lasts until vo has stayed inside the band that long after
// reaching Vref, and so does every return to the band after an excursion the policy acted on;
// leaving the band restarts the count.
TEST(Modulator, CascadeStartUpEndsAfterSettlingInTheBand) {
  ActionConfig c = cascade_law(1.0, true);
  c.law_settle_s = 3 * 50e-6;
  const ActionSpace s(c);
  Modulator m(c, 100.0, 50e-6);
  m.reset(0.0);
  int k = 0;
  // Whether full on differs from the law: above Vref it asks for 20 A, the law for less.
  const auto override_applies = [&](double vo_v) {
    const control::Measurement x{50e-6 * k++, vo_v, 3.0, 200.0};
    const double law = m.level(x, 50e-6);
    return m.finish(s.duty(0, law), x) != law;
  };
  EXPECT_FALSE(override_applies(100.5));  // reaches Vref: 1 period in band
  EXPECT_FALSE(override_applies(101.5));  // overshoot out of the band: still the start-up
  EXPECT_FALSE(override_applies(100.5));  // 1
  EXPECT_FALSE(override_applies(100.2));  // 2
  EXPECT_FALSE(override_applies(100.1));  // 3 periods in band: the start-up is over
  EXPECT_TRUE(override_applies(103.0));   // now a 3 V excursion is the policy's
  EXPECT_TRUE(override_applies(102.5));   // and goes on being
  EXPECT_FALSE(override_applies(100.5));  // back in the band: the law holds again, 1
  EXPECT_FALSE(override_applies(103.0));  // out of the band before settling: still the law
  EXPECT_FALSE(override_applies(100.5));  // 1
  EXPECT_FALSE(override_applies(100.2));  // 2
  EXPECT_FALSE(override_applies(100.1));  // 3: settled
  EXPECT_TRUE(override_applies(103.0));   // the next excursion is the policy's
  m.reset(0.0);
  EXPECT_FALSE(override_applies(100.5));  // reset: a new start-up
  EXPECT_FALSE(override_applies(103.0));
}

struct LoopPeriod {
  double vo_v, duty;
  bool forced, overrode;
};

// The cascade on toc's own lossless model (control::period_map) with a 3 -> 9 A load-current
// step at period 200, action(k) in period k.
std::vector<LoopPeriod> toc_action_loop(const ActionConfig& c,
                                        const std::function<int(int)>& action_at) {
  const ActionSpace s(c);
  Modulator m(c, 100.0, 50e-6);
  const control::TocConfig plant;  // 2 mH, 150 uF, 50 us
  control::StatePoint x{3.0, 100.0};
  m.reset(x.vo_v);
  std::vector<LoopPeriod> out;
  for (int k = 0; k < 400; ++k) {
    const control::Measurement meas{50e-6 * k, x.vo_v, x.il_a, 200.0};
    const int action = action_at(k);
    const double d = m.finish(s.duty(action, m.level(meas, 50e-6)), meas, s.delegates(action));
    out.push_back({x.vo_v, d, m.law_forced(), m.overrode()});
    x = control::period_map(plant, x, d, k < 200 ? 3.0 : 9.0, 200.0);
  }
  return out;
}

// The toc action comes after the carrier grid: until toc takes an excursion it gives the law's
// duty, and the critic tells it apart by features no carrier has (zeta 0).
// The law is the cascade action whose duty is the PI's own (d = m); other signals have none.
TEST(ActionSpace, FindsTheCascadeLawsAction) {
  const ActionSpace law(cascade_law(0.5, false));
  ASSERT_GE(law.law_action(), 0);
  for (double m : {0.12, 0.5, 0.83}) EXPECT_NEAR(law.duty(law.law_action(), m), m, 1e-12);
  EXPECT_EQ(law.toc_action(), -1);
  EXPECT_EQ(ActionSpace(ActionConfig::paper_carrier()).law_action(), -1);
  ActionConfig no_law = cascade_law(0.5, false);
  no_law.xi = {-1.0, 2.0};
  EXPECT_EQ(ActionSpace(no_law).law_action(), -1);
}

TEST(ActionSpace, TheTocActionFollowsTheGridWithTheLawsDuty) {
  ActionConfig c = cascade_law(0.5, false);
  c.toc_action = true;
  const ActionSpace s(c);
  ASSERT_EQ(s.size(), 4);
  EXPECT_TRUE(s.delegates(3));
  EXPECT_FALSE(s.delegates(1));
  EXPECT_EQ(s.duty(3, 0.37), s.duty(1, 0.37));
  EXPECT_EQ(s.features()(3, 1), 0.0f);
  for (int a = 0; a < 3; ++a) EXPECT_GT(s.features()(a, 1), 0.0f);
  EXPECT_EQ(s.toc_action(), 3);
  EXPECT_EQ(s.law_action(), 1);
  ActionConfig constant = ActionConfig::paper_carrier();
  constant.toc_action = true;
  EXPECT_NE(validate(constant).message().find("toc_action"), std::string::npos);
  c.toc.handover_v = -1.0;
  EXPECT_NE(validate(c).message().find("toc_handover_v"), std::string::npos);
}

// Held, the toc action leaves the steady state to the law, takes the load step's excursion
// from its first sample outside the band until toc hands over near the equilibrium, and the
// law carries on from there: back inside +-0.2 % sooner than the law alone.
TEST(Modulator, TheTocActionTakesTheExcursionUntilTocHandsOver) {
  ActionConfig c = cascade_law(0.5, false);
  c.toc_action = true;
  c.toc.handover_a = 1.0;
  const std::vector<LoopPeriod> toc = toc_action_loop(c, [](int) { return 3; });
  const std::vector<LoopPeriod> law = toc_action_loop(c, [](int) { return 1; });
  for (int k = 150; k < 200; ++k) ASSERT_TRUE(toc[k].forced) << "steady, period " << k;
  int engaged = -1, handed = -1;
  for (int k = 200; k < 400 && handed < 0; ++k) {
    if (engaged < 0 && toc[k].overrode) {
      engaged = k;
      EXPECT_FALSE(toc[k].forced);  // the action decided this period
    } else if (engaged >= 0 && !toc[k].overrode) {
      handed = k;
    } else if (engaged >= 0) {
      EXPECT_TRUE(toc[k].forced) << "toc keeps the excursion, period " << k;
    }
  }
  ASSERT_GT(engaged, 200);
  EXPECT_LT(engaged, 205);  // the first sample 0.5 V low
  ASSERT_GT(handed, engaged);
  EXPECT_LT(handed - engaged, 20);
  for (int k = handed; k < 400; ++k) {
    EXPECT_FALSE(toc[k].overrode) << "the law keeps it, period " << k;
    EXPECT_NEAR(toc[k].duty, 0.5, 0.05) << "no bump at the hand-over, period " << k;
  }
  auto settled = [](const std::vector<LoopPeriod>& run) {
    int last_out = 200;
    for (int k = 200; k < 400; ++k)
      if (std::abs(run[k].vo_v - 100.0) > 0.2) last_out = k;
    return last_out - 200 + 1;  // periods after the step until it stays inside +-0.2 %
  };
  EXPECT_LE(settled(toc), 12);  // toc's <= 0.6 ms
  EXPECT_LT(settled(toc), settled(law));
}

// With toc_take_back the law action ends toc's excursion at once; without it toc keeps it.
TEST(Modulator, TakeBackEndsTocsExcursionOnTheNextOtherAction) {
  ActionConfig c = cascade_law(0.5, false);
  c.toc_action = true;
  c.toc.handover_a = 1.0;
  const std::vector<LoopPeriod> all = toc_action_loop(c, [](int) { return 3; });
  int e = 200;  // the period toc engages: the first sample 0.5 V low
  while (e < 400 && !all[e].overrode) ++e;
  ASSERT_LT(e, 210);
  // toc until one period after it engaged, then the law action.
  const auto toc_then_law = [e](int k) { return k <= e + 1 ? 3 : 1; };
  const std::vector<LoopPeriod> kept = toc_action_loop(c, toc_then_law);
  c.toc_take_back = true;
  const std::vector<LoopPeriod> back = toc_action_loop(c, toc_then_law);
  ASSERT_TRUE(kept[e + 1].overrode && back[e + 1].overrode);  // toc has it in both
  EXPECT_FALSE(back[e + 1].forced);                           // with take-back the action decides
  EXPECT_TRUE(kept[e + 2].overrode);                          // the law action: toc keeps it
  EXPECT_TRUE(kept[e + 2].forced);
  EXPECT_FALSE(back[e + 2].overrode);  // taken back: the law runs
  EXPECT_NE(kept[e + 2].duty, back[e + 2].duty);
  ActionConfig bad = cascade_law(0.5, false);
  bad.toc_take_back = true;  // no toc action to take back from
  EXPECT_NE(validate(bad).message().find("toc_take_back"), std::string::npos);
}

TEST(Modulator, CascadeRefusesBadGainsAndBand) {
  ActionConfig c = cascade_law(1.0, true);
  c.cascade.kvi = -1.0;
  EXPECT_NE(validate(c).message().find("cascade_kvi"), std::string::npos);
  c = cascade_law(-1.0, true);
  EXPECT_NE(validate(c).message().find("law_band_v"), std::string::npos);
  c = cascade_law(1.0, true);
  c.law_settle_s = -1e-3;
  EXPECT_NE(validate(c).message().find("law_settle_s"), std::string::npos);
  c = cascade_law(0.0, true);
  c.law_settle_s = 1e-3;  // no band to settle in
  EXPECT_NE(validate(c).message().find("law_settle_s"), std::string::npos);
}

TEST(Modulator, CurrentLimitSkipsPulsesAtTheLimitOnly) {
  ActionConfig c = feedback_carrier();
  EXPECT_DOUBLE_EQ(Modulator(c, 100.0).limit_current(0.7, 500.0), 0.7);  // 0 = no limit
  c.current_limit_a = 20.0;
  const Modulator m(c, 100.0);
  EXPECT_DOUBLE_EQ(m.limit_current(0.7, 19.9), 0.7);
  EXPECT_DOUBLE_EQ(m.limit_current(0.7, 20.0), 0.0);
  c.current_limit_a = -1.0;
  EXPECT_NE(validate(c).message().find("current_limit_a"), std::string::npos);
}

TEST(ConverterEnv, CurrentLimitBoundsTheStartUpInrush) {
  // Full on from rest: without a limit iL rings far past 20 A; with it, a period that starts
  // at the limit is skipped, so iL stays below the limit plus one period's rise (Vin T / L).
  EnvConfig e;
  e.num_envs = 1;
  e.start_rest_prob = 1.0;
  e.load_steps_per_episode = 0;
  ObservationConfig obs;
  obs.features = {Feature::kIl};  // iL / 10 A
  auto peak_il = [&](double limit_a) {
    ActionConfig c = feedback_carrier();
    c.current_limit_a = limit_a;
    const ActionSpace actions(c);
    ConverterEnv env(e, obs, {}, actions, {}, {}, 100.0, 1);
    env.reset_all();
    double peak = 0.0;
    for (int k = 0; k < 40; ++k) {  // 2 ms of action 0, full on
      env.step({0}, nullptr);
      if (env.last().terminated[0]) break;
      peak = std::max(peak, env.last().obs(0, 0) * 10.0);
    }
    return peak;
  };
  EXPECT_GT(peak_il(0.0), 30.0);
  EXPECT_LT(peak_il(20.0), 20.0 + 200.0 * 50e-6 / 2e-3 + 0.1);
  EXPECT_GT(peak_il(20.0), 19.0);
}

}  // namespace
}  // namespace buckrl::rl
