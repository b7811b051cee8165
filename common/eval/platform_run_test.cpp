// The controller on its digital platform (computation delay, ADC, DPWM), run on the switched
// plant: each effect seen where analysis puts it.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "eval/baselines.hpp"
#include "eval/compare.hpp"
#include "eval/metrics.hpp"
#include "eval/runner.hpp"

namespace buckrl::eval {
namespace {

sim::SimulatorOptions rk4() {
  sim::SimulatorOptions o;
  o.integrator = sim::IntegratorKind::kRk4;  // held against CVODE by the integrator tests
  return o;
}

struct PlatformRunResult {
  RunResult run;
  Metrics metrics;
  bool limit_cycles() const {
    for (const auto& e : metrics.events)
      if (e.limit_cycle) return true;
    return false;
  }
};

PlatformRunResult run(const std::string& controller, const Scenario& s) {
  auto c = make_baseline(controller, s);
  PlatformRunResult r{run_scenario(s, *c, rk4()), {}};
  r.metrics = compute_metrics(s, r.run);
  return r;
}

TEST(PlatformRun, AnAllZeroPlatformSectionReproducesTheIdealRunBitForBit) {
  const Scenario ideal = load_scenario("paper-900w");
  const std::string path = ::testing::TempDir() + "/zero-platform.toml";
  {
    std::ifstream in(ideal.file);
    std::ofstream out(path);
    out << in.rdbuf()
        << "\n[platform]\ndelay_periods = 0.0\ndpwm_counts = 0\n[platform.vo]\nbits = 0\n"
           "noise_rms = 0.0\n";
  }
  const Scenario zero = load_scenario(path);
  const RunResult a = run("pi-tuned", ideal).run, b = run("pi-tuned", zero).run;
  ASSERT_EQ(a.trace.size(), b.trace.size());
  for (std::size_t i = 0; i < a.trace.size(); ++i) {
    ASSERT_EQ(a.trace[i].vo_v, b.trace[i].vo_v) << i;
    ASSERT_EQ(a.trace[i].il_a, b.trace[i].il_a) << i;
    ASSERT_EQ(a.trace[i].duty, b.trace[i].duty) << i;
  }
  for (const SamplePoint& p : a.samples) ASSERT_EQ(p.duty_commanded, p.duty_applied);
}

TEST(PlatformRun, TheControllerSeesTheAdcsReadingsAndTheTraceKeepsTheTrueState) {
  Scenario s = load_scenario("paper-900w");
  s.platform.vo = {12, 0.0, 150.0};
  s.platform.il = {12, -10.0, 30.0};
  const PlatformRunResult r = run("pi", s);
  ASSERT_EQ(r.run.status, RunStatus::kOk) << r.run.message;
  const double lsb_v = 150.0 / 4096, lsb_a = 40.0 / 4096;
  std::size_t k = 0;  // the trace point at each sampling instant
  for (const SamplePoint& p : r.run.samples) {
    ASSERT_NEAR(p.vo_read_v / lsb_v, std::round(p.vo_read_v / lsb_v), 1e-6) << p.t_s;
    ASSERT_NEAR((p.il_read_a + 10.0) / lsb_a, std::round((p.il_read_a + 10.0) / lsb_a), 1e-6);
    while (k < r.run.trace.size() && r.run.trace[k].t_s < p.t_s - 1e-12) ++k;
    ASSERT_LT(k, r.run.trace.size());
    ASSERT_LE(std::fabs(p.vo_read_v - r.run.trace[k].vo_v), 0.5 * lsb_v + 1e-9) << p.t_s;
  }
}

TEST(PlatformRun, TheDpwmQuantizesEveryAppliedDutyToTimerCounts) {
  Scenario s = load_scenario("paper-900w");
  s.platform.dpwm_counts = 5000;  // a 100 MHz timer at 20 kHz
  const PlatformRunResult r = run("pi-tuned", s);
  bool any_off_grid = false;
  for (const SamplePoint& p : r.run.samples) {
    ASSERT_NEAR(p.duty_applied * 5000, std::round(p.duty_applied * 5000), 1e-9) << p.t_s;
    any_off_grid = any_off_grid ||
                   std::fabs(p.duty_commanded * 5000 - std::round(p.duty_commanded * 5000)) > 1e-6;
  }
  EXPECT_TRUE(any_off_grid);  // the PI commands finer duties than the timer makes
  for (const TracePoint& p : r.run.trace)
    ASSERT_NEAR(p.duty * 5000, std::round(p.duty * 5000), 1e-9) << p.t_s;
}

TEST(PlatformRun, TheNoiseTheControllerSeesHasTheConfiguredSpread) {
  Scenario s = load_scenario("paper-900w");
  s.platform.vo.noise_rms = 0.2;
  const PlatformRunResult r = run("pi", s);
  double sum = 0, sq = 0;
  long n = 0;
  std::size_t k = 0;
  for (const SamplePoint& p : r.run.samples) {
    while (k < r.run.trace.size() && r.run.trace[k].t_s < p.t_s - 1e-12) ++k;
    const double e = p.vo_read_v - r.run.trace[k].vo_v;
    sum += e;
    sq += e * e;
    ++n;
  }
  const double sd = std::sqrt(sq / n - (sum / n) * (sum / n));
  EXPECT_NEAR(sd, 0.2, 0.2 * 0.06);  // 4000 samples: the spread within a few % of sigma
  EXPECT_NEAR(sum / n, 0.0, 4 * 0.2 / std::sqrt(n));
}

// One period of computation delay costs the loops omega_c T of phase: about 26 degrees at
// Table II's 9000 rad/s current loop, more at pi-tuned's faster loops, which then oscillate.
TEST(PlatformRun, OnePeriodOfDelayMakesTheTunedPiLimitCycleButNotTheSlowTableTwoPi) {
  Scenario s = load_scenario("paper-900w");
  EXPECT_FALSE(run("pi-tuned", s).limit_cycles());
  s.platform.delay_periods = 1.0;
  const PlatformRunResult tuned = run("pi-tuned", s), table_two = run("pi", s);
  EXPECT_TRUE(tuned.limit_cycles());
  EXPECT_FALSE(table_two.limit_cycles());
  EXPECT_EQ(table_two.run.status, RunStatus::kOk) << table_two.run.message;
}

namespace {

// A network analyser's injection at the duty: the wrapped controller's duty x plus a small
// sine makes the commanded duty y; the loop gain broken there is L = -X / Y at the sine's
// frequency (the delay, between y and the plant, is inside the loop).
struct DutyInjection : control::Controller {
  DutyInjection(std::unique_ptr<control::Controller> c, double w_rad, double period_s)
      : inner(std::move(c)), w_rad_per_period(w_rad * period_s) {}
  void reset() override {
    inner->reset();
    x.clear();
    y.clear();
  }
  double update(const control::Measurement& m) override {
    const double d = inner->update(m);
    x.push_back(d);
    y.push_back(d + 0.005 * std::sin(w_rad_per_period * static_cast<double>(y.size())));
    return y.back();
  }
  std::string name() const override { return "injected"; }
  std::unique_ptr<control::Controller> inner;
  double w_rad_per_period;
  std::vector<double> x, y;
};

// The loop gain at w from the last `periods` samples (whole cycles of the sine).
std::complex<double> loop_gain(const DutyInjection& c, std::size_t periods) {
  std::complex<double> xs, ys;
  for (std::size_t k = c.y.size() - periods; k < c.y.size(); ++k) {
    const std::complex<double> e = std::polar(1.0, -c.w_rad_per_period * static_cast<double>(k));
    xs += c.x[k] * e;
    ys += c.y[k] * e;
  }
  return -xs / ys;
}

}  // namespace

// The phase margin one period of computation delay takes from the Table II loops: omega_c T.
// Measured as a frequency response analyser would, with a sine injected at the duty at fs / 14
// (1.43 kHz, by the current loop's crossover kcp Vin / L = 9000 rad/s: |L| near 1 there) on
// the switched plant at 300 W: the delay leaves |L| and turns its phase by -2 pi / 14
// (25.7 degrees); the margin left is printed.
TEST(PlatformRun, OnePeriodOfDelayTakesOmegaCTFromTheTableTwoLoopsPhaseMargin) {
  Scenario s = load_scenario("paper-900w");
  s.load_w = sim::StepSchedule(300.0);
  s.t_end_s = 0.06;
  const double period = s.plant.period_s(), w = 2.0 * M_PI / (14.0 * period);
  const std::size_t cycles = 14 * 40;  // the last 40 cycles, 28 ms in from 60
  auto measure = [&](double delay_periods) {
    s.platform.delay_periods = delay_periods;
    DutyInjection c(make_baseline("pi", s), w, period);
    const RunResult r = run_scenario(s, c, rk4());
    EXPECT_EQ(r.status, RunStatus::kOk) << r.message;
    return loop_gain(c, cycles);
  };
  const std::complex<double> ideal = measure(0.0), late = measure(1.0);
  EXPECT_GT(std::abs(ideal), 0.5);
  EXPECT_LT(std::abs(ideal), 2.0);
  EXPECT_NEAR(std::abs(late) / std::abs(ideal), 1.0, 0.02);
  const double turned = std::arg(late / ideal);  // rad
  EXPECT_NEAR(turned, -w * period, 0.02);
  std::printf(
      "Table II loops at %.0f Hz: |L| %.3f, phase margin %.1f deg ideal, %.1f deg "
      "with one period of delay\n",
      w / (2.0 * M_PI), std::abs(ideal), 180.0 + std::arg(ideal) * 180.0 / M_PI,
      180.0 + std::arg(late) * 180.0 / M_PI);
}

// Peterchev and Sanders: with integral action, a DPWM step coarser than what one ADC LSB means
// at the output has no level that reads Vref, so the loop hunts between two; a finer DPWM
// holds a level within the LSB.
TEST(PlatformRun, ADpwmCoarserThanTheAdcLsbLimitCyclesUnderIntegralActionAndAFinerOneDoesNot) {
  Scenario s = load_scenario("paper-900w");
  s.platform.vo = {12, 0.0, 150.0};  // 36.6 mV per LSB
  s.platform.dpwm_counts = 200;      // Vin / 200 = 1 V per count at the output
  EXPECT_TRUE(run("pi", s).limit_cycles());
  s.platform.dpwm_counts = 100000;  // 2 mV per count
  EXPECT_FALSE(run("pi", s).limit_cycles());
}

// Dead time (iL > 0) loses Vin td f + 2 Vf td f of the node's average and a conducting switch
// Ron IL: an integrating loop holding Vref makes them up with duty, (td f (Vin + 2 Vf) +
// Ron IL) / Vin more of it (0.0048 here).
TEST(PlatformRun, DeadTimeAndSwitchResistanceShiftTheSteadyDutyByTheirVoltSecondLoss) {
  Scenario s = load_scenario("paper-startup");  // 300 W held at 100 V: IL = 3 A
  auto steady_duty = [&] {
    const PlatformRunResult r = run("pi-tuned", s);
    double sum = 0.0;
    long n = 0;
    for (const SamplePoint& p : r.run.samples)
      if (p.t_s > s.t_end_s - 0.01) sum += p.duty_applied, ++n;
    return sum / n;
  };
  const double ideal = steady_duty();
  s.plant.dead_time_s = 200e-9;
  s.plant.body_diode_drop_v = 1.0;
  s.plant.switch_resistance_ohm = 0.05;
  const double tdf = s.plant.dead_time_s * s.plant.switching_frequency_hz;
  const double expected = (tdf * (200.0 + 2.0 * 1.0) + 0.05 * 3.0) / 200.0;
  EXPECT_NEAR(steady_duty() - ideal, expected, 0.03 * expected);
}

// A load step changes the capacitor current at once, so the output (across C and its ESR) and
// what the vo sensor reads jump by ESR x dI while the capacitor voltage is continuous.
TEST(PlatformRun, TheOutputJumpsByEsrTimesTheLoadStepAndTheSensorSeesIt) {
  Scenario s = load_scenario("paper-900w");
  s.plant.capacitor_esr_ohm = 0.1;
  const PlatformRunResult r = run("pi-tuned", s);
  ASSERT_EQ(r.run.status, RunStatus::kOk) << r.run.message;
  const double t_step = 0.08;
  const auto before = std::find_if(
      r.run.trace.begin(), r.run.trace.end(),
      [&](const TracePoint& p) { return std::fabs(p.t_s - t_step) < 1e-9 && p.p_cpl_w == 300.0; });
  const auto read =
      std::find_if(r.run.samples.begin(), r.run.samples.end(),
                   [&](const SamplePoint& p) { return std::fabs(p.t_s - t_step) < 1e-9; });
  ASSERT_NE(before, r.run.trace.end());
  ASSERT_NE(read, r.run.samples.end());
  const double di_a = (900.0 - 300.0) / before->vo_v;  // the CPL's current step at this voltage
  EXPECT_NEAR(before->vo_v - read->vo_read_v, 0.1 * di_a, 0.01 * 0.1 * di_a);
}

// An anti-alias filter on the Vin sensor: after the sag 200 -> 170 V the reading relaxes as
// the RC's closed form, 170 + 30 exp(-(t - t_step) / tau), at every later sample.
TEST(PlatformRun, TheInputFilterRelaxesAfterAStepAsItsRcClosedForm) {
  Scenario s = load_scenario("vin-step");
  s.platform.vin.filter_hz = 500.0;
  s.t_end_s = 0.09;
  const PlatformRunResult r = run("pi", s);
  ASSERT_EQ(r.run.status, RunStatus::kOk) << r.run.message;
  const double tau = s.platform.vin.filter_tau_s(), t_step = 0.08;
  int checked = 0;
  for (const SamplePoint& p : r.run.samples) {
    if (p.t_s < t_step - 1e-9) {
      ASSERT_NEAR(p.vin_read_v, 200.0, 1e-9) << p.t_s;  // settled on the steady input
      continue;
    }
    ASSERT_NEAR(p.vin_read_v, 170.0 + 30.0 * std::exp(-(p.t_s - t_step) / tau), 1e-9) << p.t_s;
    ++checked;
  }
  EXPECT_GT(checked, 150);
}

namespace {

struct ConstantDuty : control::Controller {
  void reset() override {}
  double update(const control::Measurement&) override { return 0.5; }
  std::string name() const override { return "duty 0.5"; }
};

}  // namespace

// Sampled at the period's start, an unfiltered iL sensor reads the ripple's valley, half the
// ripple below the average; a 1 kHz anti-alias filter (fs / 20) reads the average, the ripple
// attenuated about 20-fold. Open loop at a fixed duty into a resistor, in steady state.
TEST(PlatformRun, AnAntiAliasFilterReadsTheRipplesAverageInsteadOfItsValley) {
  Scenario s = load_scenario("paper-900w");
  s.load_w = sim::StepSchedule(0.0);
  s.plant.load_resistance_ohm = 10.0;
  s.t_end_s = 0.06;  // some ten times 2 R C: settled
  auto last_period = [&](const sim::PlatformConfig& platform, double& mean_a, double& ripple_a) {
    s.platform = platform;
    ConstantDuty c;
    const RunResult r = run_scenario(s, c, rk4());
    EXPECT_EQ(r.status, RunStatus::kOk) << r.message;
    const double t0 = r.samples.back().t_s - s.plant.period_s();
    double lo = 1e9, hi = -1e9;
    for (const TracePoint& p : r.trace)
      if (p.t_s > t0 - 1e-12 && p.t_s <= r.samples.back().t_s + 1e-12) {
        lo = std::min(lo, p.il_a);
        hi = std::max(hi, p.il_a);
      }
    mean_a = 0.5 * (lo + hi);  // a triangle's average
    ripple_a = hi - lo;
    return r.samples.back().il_read_a;
  };
  double mean_a = 0.0, ripple_a = 0.0;
  const double raw = last_period({}, mean_a, ripple_a);
  EXPECT_NEAR(ripple_a, 200.0 * 0.25 * s.plant.period_s() / s.plant.inductance_h, 0.05);
  EXPECT_NEAR(raw, mean_a - 0.5 * ripple_a, 0.05 * ripple_a);
  sim::PlatformConfig filtered;
  filtered.il.filter_hz = 1e3;
  const double read = last_period(filtered, mean_a, ripple_a);
  EXPECT_LT(std::fabs(read - mean_a), 0.1 * 0.5 * ripple_a);
}

// The shipped MCU scenarios: the paper's plant and steps on one typical digital-control setup.
TEST(PlatformRun, TheMcuScenariosCarryTheirPlatformAndEveryControllerRunsThem) {
  for (const char* name : {"mcu-startup", "mcu-500w", "mcu-900w"}) {
    const Scenario s = load_scenario(name);
    EXPECT_EQ(s.platform.delay_periods, 1.0) << name;
    EXPECT_GT(s.plant.dead_time_s, 0.0) << name;
    EXPECT_GT(s.plant.body_diode_drop_v, 0.0) << name;
    EXPECT_GT(s.plant.switch_resistance_ohm, 0.0) << name;
    EXPECT_GT(s.plant.capacitor_esr_ohm, 0.0) << name;
    EXPECT_EQ(s.platform.dpwm_counts, 5000) << name;
    for (const sim::AdcChannel* ch : {&s.platform.vo, &s.platform.il, &s.platform.vin}) {
      EXPECT_EQ(ch->bits, 12) << name;
      EXPECT_GT(ch->noise_rms, 0.0) << name;
    }
    const Scenario paper = load_scenario(std::string("paper-") + (name + 4));
    EXPECT_EQ(s.load_w.steps().size(), paper.load_w.steps().size()) << name;
    for (const char* c : {"pi", "pi-tuned", "smc"})
      EXPECT_EQ(run(c, s).run.status, RunStatus::kOk) << name << " " << c;
  }
}

// On a real sensor every controller sits at the vo ADC's gain error and ripples with its noise:
// those floors are not offsets or limit cycles, and two controllers at them tie.
TEST(PlatformRun, TheVerdictAllowsForTheSensorsErrorAndNoiseFloors) {
  const Scenario s = load_scenario("mcu-900w");
  EXPECT_NEAR(sensor_error_floor_v(s.platform.vo, 100.0), 100.0 - 100.0 / 1.002 + 75.0 / 4096,
              1e-9);
  const PlatformRunResult pi = run("pi", s), smc = run("smc", s), tuned = run("pi-tuned", s);
  for (const PlatformRunResult* r : {&pi, &smc})
    for (const EventMetrics& e : r->metrics.events) {
      EXPECT_GT(std::fabs(e.ss_mean_error_v), kOffsetV) << e.kind;    // the gain error shows
      EXPECT_FALSE(e.offset) << e.kind;                               // but is no offset
      EXPECT_GT(e.ss_ripple_pp_v, 1.5 * e.ripple_floor_v) << e.kind;  // noise ripple shows
      EXPECT_FALSE(e.limit_cycle) << e.kind;                          // but is no limit cycle
    }
  EXPECT_TRUE(tuned.limit_cycles());  // 3.4-3.6 V p-p is far above the noise floor
  const Comparison c = compare_metrics(smc.metrics, pi.metrics);
  for (const MetricComparison& m : c.metrics) {
    if (m.metric != "abs_ss_error_v" && m.metric != "ripple_v" && m.metric != "settle_0p2pct_s")
      continue;
    EXPECT_EQ(m.outcome, 0) << m.event << " " << m.metric;  // both at the floors: a tie
  }
  // The +-0.2 % band (0.2 V) lies inside the 0.2 % gain error: unresolved on the MCU, resolved
  // on the ideal platform, where the fine band is compared as before.
  for (const EventMetrics& e : pi.metrics.events) EXPECT_TRUE(e.fine_band_unresolved) << e.kind;
  for (const EventMetrics& e : run("pi", load_scenario("paper-900w")).metrics.events)
    EXPECT_FALSE(e.fine_band_unresolved) << e.kind;
}

}  // namespace
}  // namespace buckrl::eval
