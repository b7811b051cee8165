#include "eval/runner.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "control/pi.hpp"
#include "eval/metrics.hpp"

namespace buckrl::eval {
namespace {

class PaperScenario : public ::testing::TestWithParam<const char*> {};

TEST_P(PaperScenario, PiHoldsReferenceWithinPointTwoVoltsAndRecoversFromEveryStep) {
  const Scenario s = load_scenario(GetParam());
  control::DoubleLoopPi pi(s.pi);
  sim::SimulatorOptions o;  // switched, CVODE reference
  const RunResult r = run_scenario(s, pi, o);
  ASSERT_EQ(r.status, RunStatus::kOk) << r.message;
  const Metrics m = compute_metrics(s, r);
  for (const EventMetrics& e : m.events) {
    EXPECT_LT(std::abs(e.ss_mean_error_v), 0.2) << e.kind << " at " << e.t_s;
    ASSERT_TRUE(e.settling_0p2pct_s.has_value()) << e.kind << " at " << e.t_s;
    EXPECT_LT(e.t_s + *e.settling_0p2pct_s, e.t_end_s - 0.005);
    // Every point of the steady tail inside 100 V +- 0.2 V (ripple included).
    for (const TracePoint& p : r.trace)
      if (p.t_s > e.t_end_s - 0.005 && p.t_s <= e.t_end_s) {
        ASSERT_LT(std::abs(p.vo_v - s.vref_v), 0.2) << "t = " << p.t_s;
      }
  }
}

INSTANTIATE_TEST_SUITE_P(Paper, PaperScenario,
                         ::testing::Values("paper-startup", "paper-500w", "paper-900w"),
                         [](const auto& info) {
                           std::string n = info.param;
                           for (char& c : n)
                             if (c == '-') c = '_';
                           return n;
                         });

// Regression: the clamping anti-windup used to test the limit on the next integral value
// only, so at high integral gains one step larger than the headroom froze the voltage
// integral with its output unsaturated; after 1000 -> 100 W the output stayed 5.5 V high.
TEST(Runner, HighGainPiRecoversFromTheWidestStepWithoutOffset) {
  Scenario s = load_scenario("step-1000w");
  s.pi.kvp = 1.0;
  s.pi.kvi = 2000.0;
  s.pi.kcp = 0.1;
  s.pi.kci = 300.0;
  control::DoubleLoopPi pi(s.pi);
  const RunResult r = run_scenario(s, pi, {});
  ASSERT_EQ(r.status, RunStatus::kOk) << r.message;
  const Metrics m = compute_metrics(s, r);
  ASSERT_EQ(m.events.size(), 3u);
  for (const EventMetrics& e : m.events) {
    EXPECT_LT(std::abs(e.ss_mean_error_v), 0.01) << event_label(e);
    EXPECT_TRUE(e.settling_0p2pct_s.has_value()) << event_label(e);
  }
}

struct Combo {
  sim::Fidelity fidelity;
  sim::IntegratorKind kind;
  double tol_v;
};

void PrintTo(const Combo& c, std::ostream* os) {
  *os << sim::to_string(c.fidelity) << "/" << sim::to_string(c.kind);
}

class ClosedLoopAgreement : public ::testing::TestWithParam<Combo> {};

TEST_P(ClosedLoopAgreement, MatchesCvodeOnPaper900w) {
  const Scenario s = load_scenario("paper-900w");
  sim::SimulatorOptions ref_opt;
  ref_opt.fidelity = GetParam().fidelity;
  ref_opt.observe_per_segment = 1;
  sim::SimulatorOptions opt = ref_opt;
  opt.integrator = GetParam().kind;
  opt.integrator_options.rtol = 1e-9;
  control::DoubleLoopPi a(s.pi), b(s.pi);
  const RunResult ref = run_scenario(s, a, ref_opt);
  const RunResult got = run_scenario(s, b, opt);
  ASSERT_EQ(ref.trace.size(), got.trace.size());
  double worst = 0.0;
  for (size_t i = 0; i < ref.trace.size(); ++i)
    worst = std::max(worst, std::abs(ref.trace[i].vo_v - got.trace[i].vo_v));
  EXPECT_LT(worst, GetParam().tol_v);
}

INSTANTIATE_TEST_SUITE_P(
    Integrators, ClosedLoopAgreement,
    ::testing::Values(Combo{sim::Fidelity::kSwitched, sim::IntegratorKind::kErk, 1e-4},
                      Combo{sim::Fidelity::kSwitched, sim::IntegratorKind::kRk4, 2e-3},
                      Combo{sim::Fidelity::kAveraged, sim::IntegratorKind::kErk, 1e-4},
                      Combo{sim::Fidelity::kAveraged, sim::IntegratorKind::kRk4, 2e-3}),
    [](const auto& info) {
      return std::string(sim::to_string(info.param.fidelity)) + "_" +
             std::string(sim::to_string(info.param.kind));
    });

TEST(Runner, OpenLoopCollapseEndsWithStatusAndFiniteTrace) {
  const Scenario s = load_scenario("paper-900w");
  control::ConstantDuty d(0.5);
  const RunResult r = run_scenario(s, d, {});
  EXPECT_EQ(r.status, RunStatus::kCollapsed);
  EXPECT_NE(r.message.find("collapsed"), std::string::npos);
  ASSERT_FALSE(r.trace.empty());
  EXPECT_LT(r.trace.back().t_s, s.t_end_s);
  for (const TracePoint& p : r.trace) {
    ASSERT_TRUE(std::isfinite(p.vo_v) && std::isfinite(p.il_a) && std::isfinite(p.d1_a_per_s) &&
                std::isfinite(p.d2_v_per_s));
  }
}

TEST(Runner, UncertaintiesAreZeroAtNominalAndNonZeroOffNominal) {
  const Scenario nominal = load_scenario("paper-900w");
  control::DoubleLoopPi pi(nominal.pi);
  const RunResult r = run_scenario(nominal, pi, {});
  for (const TracePoint& p : r.trace) {
    ASSERT_EQ(p.d1_a_per_s, 0.0);
    ASSERT_EQ(p.d2_v_per_s, 0.0);
  }
  const Scenario off = load_scenario("spread-low-lc");
  control::DoubleLoopPi pi2(off.pi);
  const RunResult r2 = run_scenario(off, pi2, {});
  ASSERT_EQ(r2.status, RunStatus::kOk) << r2.message;
  double max_d1 = 0, max_d2 = 0;
  for (const TracePoint& p : r2.trace) {
    max_d1 = std::max(max_d1, std::abs(p.d1_a_per_s));
    max_d2 = std::max(max_d2, std::abs(p.d2_v_per_s));
  }
  EXPECT_GT(max_d1, 1e3);
  EXPECT_GT(max_d2, 1e3);
}

}  // namespace
}  // namespace buckrl::eval
