#include "eval/metrics.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

namespace buckrl::eval {
namespace {

TEST(TimeOptimalBound, MatchesHandComputedValues) {
  // 300 -> 900 W at 100 V: dI = 6 A; L dI^2 / (2 C (Vin - Vo)) = 2e-3*36/(2*150e-6*100) = 2.4 V.
  EXPECT_NEAR(time_optimal_deviation_v(6.0, 2e-3, 150e-6, 200.0, 100.0), 2.4, 1e-12);
  // 300 -> 500 W: dI = 2 A -> 0.2667 V.
  EXPECT_NEAR(time_optimal_deviation_v(2.0, 2e-3, 150e-6, 200.0, 100.0), 0.08 / 0.3, 1e-12);
  // Step down slews at Vo / L: with Vin = 300 V the two directions differ.
  EXPECT_NEAR(time_optimal_deviation_v(-6.0, 2e-3, 150e-6, 300.0, 100.0), 2.4, 1e-12);
  EXPECT_NEAR(time_optimal_deviation_v(6.0, 2e-3, 150e-6, 300.0, 100.0), 1.2, 1e-12);
  // One 50 us period of delay with 6 A into 150 uF: 2 V.
  EXPECT_NEAR(sampling_delay_deviation_v(6.0, 150e-6, 50e-6), 2.0, 1e-12);
}

TEST(TimeOptimalRise, MatchesTheLosslessLcPhasePlane) {
  // No load: switch on for angle theta of the LC oscillation, then off; the off arc ends at
  // (vo = Vref, iL = 0) when 2 Vin^2 (1 - cos theta) = Vref^2.
  sim::PlantParams p;
  const double vin = p.vin_v, vref = 100.0;
  const double w = 1.0 / std::sqrt(p.inductance_h * p.capacitance_f);
  const double theta = std::acos(1.0 - vref * vref / (2.0 * vin * vin));
  const double phi = std::atan2(vin * std::sin(theta), vin * (1.0 - std::cos(theta)));
  EXPECT_NEAR(time_optimal_rise_s(p, vref, 0.0), (theta + phi) / w, 1e-6);  // about 1.0 ms
  // A load can only slow it.
  EXPECT_GT(time_optimal_rise_s(p, vref, 900.0), time_optimal_rise_s(p, vref, 0.0));
}

// A hand-made trajectory: at 100 V until the step at 0.1 s, a triangular dip to 97 V at
// 0.101 s, linear recovery to 100 V at 0.103 s, then flat to 0.2 s.
RunResult synthetic() {
  RunResult r;
  r.controller = "synthetic";
  auto vo = [](double t) {
    if (t < 0.1 || t >= 0.103) return 100.0;
    if (t < 0.101) return 100.0 - 3.0 * (t - 0.1) / 0.001;
    return 97.0 + 3.0 * (t - 0.101) / 0.002;
  };
  for (int k = 0; k <= 200000; ++k) {
    const double t = k * 1e-6;
    r.trace.push_back({t, vo(t), 3.0, 0.5, 300.0, 200.0, 0.0, 0.0});
  }
  // Startup window begins at 0 with vo already at 100 V, so its metrics are all zero.
  return r;
}

TEST(Metrics, SyntheticTransientByHand) {
  Scenario s;
  s.t_end_s = 0.2;
  s.load_w = sim::StepSchedule({{0.0, 300.0}, {0.1, 900.0}});
  s.vin_v = sim::StepSchedule(200.0);
  const Metrics m = compute_metrics(s, synthetic());
  ASSERT_EQ(m.events.size(), 2u);
  const EventMetrics& e = m.events[1];
  EXPECT_EQ(e.kind, "load");
  EXPECT_NEAR(e.peak_deviation_v, 3.0, 1e-9);
  EXPECT_NEAR(e.peak_deviation_pct, 3.0, 1e-9);
  // Out of +-1 % while vo < 99 V: the recovery crosses 99 V at 0.101 + 2/3 * 2 ms.
  ASSERT_TRUE(e.settling_1pct_s.has_value());
  EXPECT_NEAR(*e.settling_1pct_s, 0.001 + 0.002 * 2.0 / 3.0, 2e-6);
  // +-0.2 %: crosses 99.8 V at 0.101 + 2.8/3 * 2 ms.
  EXPECT_NEAR(*e.settling_0p2pct_s, 0.001 + 0.002 * 2.8 / 3.0, 2e-6);
  // IAE: the triangle, 0.5 * 3 V * 3 ms.
  EXPECT_NEAR(e.iae_v_s, 0.5 * 3.0 * 0.003, 1e-8);
  EXPECT_NEAR(e.ss_mean_error_v, 0.0, 1e-12);
  EXPECT_NEAR(e.ss_ripple_pp_v, 0.0, 1e-12);
  ASSERT_TRUE(e.bound_v.has_value());
  EXPECT_NEAR(*e.bound_v, 2.4, 1e-12);
  EXPECT_NEAR(*e.bound_ratio, 3.0 / 2.4, 1e-9);
  EXPECT_NEAR(*e.bound_sampled_v, 4.4, 1e-9);
  EXPECT_TRUE(m.events[0].settling_1pct_s.has_value());
  EXPECT_EQ(*m.events[0].settling_1pct_s, 0.0);
}

// With a computation delay the duty answers the step a period later again: the sampled bound
// adds dI (1 + delay) T / C, here 6 A x 2 x 50 us / 150 uF = 4 V beside the 2 V of no delay.
TEST(Metrics, TheSampledBoundCountsTheComputationDelay) {
  Scenario s;
  s.t_end_s = 0.2;
  s.load_w = sim::StepSchedule({{0.0, 300.0}, {0.1, 900.0}});
  s.vin_v = sim::StepSchedule(200.0);
  const double without = *compute_metrics(s, synthetic()).events[1].bound_sampled_v;
  s.platform.delay_periods = 1.0;
  const EventMetrics e = compute_metrics(s, synthetic()).events[1];
  EXPECT_NEAR(without - *e.bound_v, 2.0, 1e-9);
  EXPECT_NEAR(*e.bound_sampled_v - *e.bound_v, 4.0, 1e-9);
}

TEST(Metrics, PeakInductorCurrentAndTheRatingPlusOnePeriodsRise) {
  Scenario s;
  s.t_end_s = 0.2;
  s.load_w = sim::StepSchedule({{0.0, 300.0}, {0.1, 900.0}});
  s.vin_v = sim::StepSchedule(200.0);
  s.current_max_a = 20.0;
  RunResult r = synthetic();
  // One 23 A spike at 0.1015 s in the dip (vo 98.5 V): the allowance is 20 A plus
  // (200 - 98.5) V * 50 us / 2 mH = 2.54 A, so 23 A breaks it.
  auto spike = std::find_if(r.trace.begin(), r.trace.end(),
                            [](const TracePoint& p) { return p.t_s >= 0.1015; });
  spike->il_a = 23.0;
  Metrics m = compute_metrics(s, r);
  const EventMetrics& e = m.events[1];
  EXPECT_EQ(e.peak_il_a, 23.0);
  EXPECT_NEAR(e.il_allowed_a, 20.0 + (200.0 - spike->vo_v) * 50e-6 / 2e-3, 1e-9);
  EXPECT_TRUE(e.current_violation);
  EXPECT_FALSE(m.events[0].current_violation);  // 3 A before the step
  EXPECT_EQ(m.events[0].peak_il_a, 3.0);
  spike->il_a = 22.0;  // within the period's rise
  m = compute_metrics(s, r);
  EXPECT_FALSE(m.events[1].current_violation);
}

TEST(Metrics, UnsettledAndTruncatedRunsHaveNoSettlingTime) {
  Scenario s;
  s.t_end_s = 0.2;
  s.load_w = sim::StepSchedule({{0.0, 300.0}, {0.1, 900.0}});
  s.vin_v = sim::StepSchedule(200.0);
  RunResult r = synthetic();
  for (auto& p : r.trace)
    if (p.t_s > 0.1) p.vo_v = 95.0;  // never recovers
  Metrics m = compute_metrics(s, r);
  EXPECT_FALSE(m.events[1].settling_1pct_s.has_value());
  EXPECT_NEAR(m.events[1].ss_mean_error_v, -5.0, 1e-12);
  r = synthetic();
  r.trace.resize(150000);  // stopped at 0.15 s
  r.status = RunStatus::kCollapsed;
  m = compute_metrics(s, r);
  EXPECT_FALSE(m.complete);
  EXPECT_FALSE(m.events[1].settling_1pct_s.has_value());
}

}  // namespace
}  // namespace buckrl::eval
