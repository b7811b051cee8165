#include "eval/compare.hpp"

#include <gtest/gtest.h>

#include "eval/report.hpp"

namespace buckrl::eval {
namespace {

EventMetrics load_step(double peak_v, double settle_s, double ripple_v) {
  EventMetrics e;
  e.kind = "load";
  e.t_s = 0.08;
  e.before = 300.0;
  e.after = 900.0;
  e.peak_deviation_v = peak_v;
  e.settling_1pct_s = settle_s;
  e.settling_0p2pct_s = 2.0 * settle_s;
  e.ss_mean_error_v = 0.0;
  e.ss_ripple_pp_v = ripple_v;
  e.iae_v_s = peak_v * settle_s;
  return e;
}

TEST(CompareMetrics, BetterEverywhereBeatsAndFloorDifferencesTie) {
  Metrics a, b;
  a.events = {load_step(5.0, 0.5e-3, 0.0521)};
  b.events = {load_step(19.6, 17e-3, 0.0530)};  // ripple 0.9 mV apart: a tie
  const Comparison c = compare_metrics(a, b);
  // peak, two settlings, |ss error|, ripple, IAE, current limit
  ASSERT_EQ(c.metrics.size(), 7u);
  EXPECT_EQ(c.wins, 4);
  EXPECT_EQ(c.ties, 3);
  EXPECT_EQ(c.losses, 0);
  EXPECT_TRUE(c.beats_on_every_metric());
  EXPECT_NE(c.summary("PI").find("beats the PI on every metric (4 better, 3 tied"),
            std::string::npos);
  // The other way round it loses four.
  const Comparison r = compare_metrics(b, a);
  EXPECT_EQ(r.losses, 4);
  EXPECT_FALSE(r.beats_on_every_metric());
  EXPECT_NE(r.summary("DQN").find("300->900W @0.08s peak_v (19.6 vs 5)"), std::string::npos);
}

// Through a 12-bit ADC over 150 V (36.6 mV a step) two peaks 20 mV apart read alike: a tie;
// 50 mV apart is a step and more: a loss. On the ideal platform 20 mV is a loss.
TEST(CompareMetrics, PeaksWithinOneStepOfTheVoAdcTie) {
  Metrics a, b;
  a.events = {load_step(7.71, 2e-3, 0.05)};
  b.events = {load_step(7.69, 2e-3, 0.05)};
  EXPECT_EQ(compare_metrics(a, b).losses, 1);
  a.events[0].peak_resolution_v = b.events[0].peak_resolution_v = 150.0 / 4096;
  EXPECT_EQ(compare_metrics(a, b).losses, 0);
  a.events[0].peak_deviation_v = 7.74;
  EXPECT_EQ(compare_metrics(a, b).losses, 1);
}

// Over noise seeds a metric is better only where all but a quarter of the pairs say so: a
// win on 4 of 6 streams and a loss on 2 is a tie, a win on 5 of 6 a win; reported values are
// the means.
TEST(CompareMetrics, OverNoiseSeedsAMetricCountsWhereAllButAQuarterAgree) {
  EXPECT_EQ(seed_quorum(6), 5);
  EXPECT_EQ(seed_quorum(8), 6);
  EXPECT_EQ(seed_quorum(1), 1);
  std::vector<Metrics> a(6), b(6);
  for (int k = 0; k < 6; ++k) {
    a[k].events = {load_step(k < 4 ? 6.0 : 8.0, 2e-3, 0.05)};  // better on 4 streams
    b[k].events = {load_step(7.0, 2e-3, 0.05)};
  }
  Comparison c = compare_over_seeds(a, b);
  ASSERT_TRUE(c.complete);
  EXPECT_EQ(c.wins, 0);
  EXPECT_EQ(c.losses, 0);
  EXPECT_NEAR(c.metrics[0].candidate, (4 * 6.0 + 2 * 8.0) / 6, 1e-12);
  EXPECT_NEAR(c.metrics[0].baseline, 7.0, 1e-12);
  a[4].events[0].peak_deviation_v = 6.5;  // now better on 5 of 6
  c = compare_over_seeds(a, b);
  EXPECT_EQ(c.wins, 1) << c.summary("b");
  for (int k = 0; k < 6; ++k) a[k].events[0].peak_deviation_v = 9.0;  // worse on all
  EXPECT_EQ(compare_over_seeds(a, b).losses, 1);
  a.pop_back();
  EXPECT_FALSE(compare_over_seeds(a, b).complete);  // unpaired
  EXPECT_FALSE(compare_over_seeds({}, {}).complete);
}

// All tied reads as a tie, not as "loses ... on 0 of N metrics".
TEST(CompareMetrics, AllTiedIsSaidAsATie) {
  Metrics a;
  a.events = {load_step(5.0, 0.5e-3, 0.0521)};
  EXPECT_EQ(compare_metrics(a, a).summary("pi-tuned"),
            "ties the pi-tuned on all 7 metrics within tolerance");
}

TEST(CompareMetrics, OneLossOrANeverSettledBandIsNotABeat) {
  Metrics a, b;
  a.events = {load_step(5.0, 0.5e-3, 0.12)};  // ripple 67 mV above the baseline
  b.events = {load_step(19.6, 17e-3, 0.053)};
  Comparison c = compare_metrics(a, b);
  EXPECT_EQ(c.losses, 1);
  EXPECT_FALSE(c.beats_on_every_metric());
  EXPECT_NE(c.summary("PI").find("ripple_v"), std::string::npos);

  a.events = {load_step(5.0, 0.5e-3, 0.053)};
  a.events[0].settling_0p2pct_s.reset();  // never settled into +-0.2 %
  c = compare_metrics(a, b);
  EXPECT_EQ(c.losses, 1);
  EXPECT_EQ(c.metrics[2].metric, "settle_0p2pct_s");
  EXPECT_EQ(c.metrics[2].outcome, -1);
  EXPECT_NE(c.summary("PI").find("settle_0p2pct_s (never vs 0.034)"), std::string::npos);
}

TEST(CompareMetrics, BreakingTheCurrentLimitLosesWhateverElseIsBetter) {
  Metrics a, b;
  a.events = {load_step(5.0, 0.5e-3, 0.053)};
  b.events = {load_step(19.6, 17e-3, 0.053)};
  a.events[0].peak_il_a = 28.6;
  a.events[0].il_allowed_a = 23.0;
  a.events[0].current_violation = true;
  b.events[0].peak_il_a = 20.4;
  Comparison c = compare_metrics(a, b);
  EXPECT_EQ(c.wins, 4);
  EXPECT_EQ(c.losses, 1);
  EXPECT_EQ(c.current_violations(), 1);
  EXPECT_FALSE(c.beats_on_every_metric());
  EXPECT_NE(c.summary("PI").find("current_limit (28.6 vs 20.4)"), std::string::npos);
  // A lower peak within the rating is no better: the limit is a constraint.
  a.events[0].current_violation = false;
  a.events[0].peak_il_a = 12.0;
  c = compare_metrics(a, b);
  EXPECT_EQ(c.losses, 0);
  EXPECT_EQ(c.metrics.back().metric, "current_limit");
  EXPECT_EQ(c.metrics.back().outcome, 0);
  // Only the baseline breaking it is a win for the candidate.
  b.events[0].current_violation = true;
  EXPECT_EQ(compare_metrics(a, b).metrics.back().outcome, 1);
  // Both breaking it tie on it (the same start-up, say): no violation against the other.
  a.events[0].current_violation = true;
  c = compare_metrics(a, b);
  EXPECT_EQ(c.metrics.back().outcome, 0);
  EXPECT_EQ(c.current_violations(), 0);
}

TEST(CompareMetrics, StartupAddsRiseTimeAndIncompleteRunsAreNotComparable) {
  EventMetrics s;
  s.kind = "startup";
  s.after = 100.0;
  s.rise_time_s = 1e-3;
  s.settling_1pct_s = 1e-3;
  s.settling_0p2pct_s = 2e-3;
  Metrics a, b;
  a.events = {s};
  s.rise_time_s = 3e-3;
  b.events = {s};
  Comparison c = compare_metrics(a, b);
  EXPECT_EQ(c.metrics.size(), 8u);
  EXPECT_EQ(c.metrics[1].metric, "rise_s");
  EXPECT_EQ(c.metrics[1].outcome, 1);
  EXPECT_TRUE(c.beats_on_every_metric());

  a.complete = false;  // e.g. collapsed under the CPL
  c = compare_metrics(a, b);
  EXPECT_FALSE(c.beats_on_every_metric());
  EXPECT_NE(c.summary("PI").find("not comparable"), std::string::npos);
}

TEST(FormatVerdicts, EachControllerAgainstThePiAndAPolicyAgainstItsLaw) {
  auto evaluated = [](const std::string& name, double peak_v) {
    Evaluated e;
    e.run.controller = name;
    e.metrics.events = {load_step(peak_v, 0.5e-3, 0.052)};
    return e;
  };
  const std::vector<Evaluated> r{evaluated("pi", 19.6), evaluated("dqn", 3.9),
                                 evaluated("hold:1", 4.0)};
  const std::string v = format_verdicts(r);
  EXPECT_NE(v.find("dqn: beats the PI on every metric"), std::string::npos) << v;
  EXPECT_NE(v.find("hold:1: beats the PI on every metric"), std::string::npos) << v;
  EXPECT_NE(v.find("dqn against hold:1: beats the hold:1 on every metric (2 better"),
            std::string::npos)
      << v;                                                 // peak and IAE
  EXPECT_EQ(format_verdicts({evaluated("dqn", 3.9)}), "");  // no PI, no verdict
}

}  // namespace
}  // namespace buckrl::eval
