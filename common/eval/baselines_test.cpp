#include "eval/baselines.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>

#include "config/paths.hpp"
#include "config/toml_reader.hpp"
#include "eval/compare.hpp"
#include "eval/runner.hpp"

namespace buckrl::eval {
namespace {

// A scenario name as a test name (gtest allows no '-').
std::string scenario_param_name(const ::testing::TestParamInfo<const char*>& info) {
  std::string n = info.param;
  std::replace(n.begin(), n.end(), '-', '_');
  return n;
}

// The path the refusal tests write to.
std::string bad_file_path() { return ::testing::TempDir() + "/ctrl-bad.toml"; }

// Loading `text` as a controller file for `s` is refused with an error that names `needle`.
void expect_refused(const Scenario& s, const std::string& text, const std::string& needle) {
  std::ofstream(bad_file_path(), std::ios::trunc) << text;
  try {
    load_controller_file(bad_file_path(), s);
    ADD_FAILURE() << "accepted: " << text;
  } catch (const config::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

class SmcOnPaper : public ::testing::TestWithParam<const char*> {};

TEST_P(SmcOnPaper, StableAtTheFloorAndWithinTheCurrentLimit) {
  const Scenario s = load_scenario(GetParam());
  const Evaluated e = evaluate_baseline("smc", s, {});
  ASSERT_EQ(e.run.status, RunStatus::kOk) << e.run.message;
  for (const EventMetrics& m : e.metrics.events) {
    EXPECT_FALSE(m.limit_cycle) << event_label(m) << " ripple " << m.ss_ripple_pp_v;
    EXPECT_FALSE(m.offset) << event_label(m) << " error " << m.ss_mean_error_v;
    EXPECT_FALSE(m.current_violation) << event_label(m) << " peak " << m.peak_il_a;
    EXPECT_TRUE(m.settling_0p2pct_s.has_value()) << event_label(m);
  }
  // The start-up is current-limited: the peak sits at the limit plus at most one period's rise.
  EXPECT_GT(e.metrics.events[0].peak_il_a, 0.95 * s.current_max_a);
}

INSTANTIATE_TEST_SUITE_P(Paper, SmcOnPaper, ::testing::Values("paper-500w", "paper-900w"),
                         scenario_param_name);

// What any controller that sees the 300 -> 900 W step one period late can do at best: the
// steady law until the first sample after the step, then full on until the dip's bottom.
double one_period_late_floor_v(Scenario s, double t_step_s) {
  struct LateFullOn : control::Controller {
    std::unique_ptr<control::Controller> law;
    double from_s = 0.0;
    void reset() override { law->reset(); }
    double update(const control::Measurement& m) override {
      return m.time_s > from_s ? 1.0 : law->update(m);
    }
    std::string name() const override { return "late full on"; }
  } c;
  c.law = make_baseline("pi-tuned", s);
  c.from_s = t_step_s + 0.5 * s.plant.period_s();
  s.t_end_s = t_step_s + 2e-3;
  const RunResult r = run_scenario(s, c, {});
  double lowest = s.vref_v;
  for (const TracePoint& p : r.trace)
    if (p.t_s >= t_step_s) lowest = std::min(lowest, p.vo_v);
  return s.vref_v - lowest;
}

// toc on the nominal plant (switched model, CVODE): the dip at the one-period-late floor,
// both paper-900w steps inside +-0.2 % within 0.6 ms, a current-limited start-up without
// overshoot beyond 0.2 V, and no limit cycle, offset or current violation anywhere.
TEST(Toc, OnTheNominalPlantItMeetsTheTimeOptimalFloors) {
  const Scenario s = load_scenario("paper-900w");
  const Evaluated e = evaluate_baseline("toc", s, {});
  ASSERT_EQ(e.run.status, RunStatus::kOk) << e.run.message;
  ASSERT_EQ(e.metrics.events.size(), 3u);
  for (const EventMetrics& m : e.metrics.events) {
    EXPECT_FALSE(m.limit_cycle) << event_label(m);
    EXPECT_FALSE(m.offset) << event_label(m);
    EXPECT_FALSE(m.current_violation) << event_label(m);
  }
  const EventMetrics &start = e.metrics.events[0], &up = e.metrics.events[1],
                     &down = e.metrics.events[2];
  EXPECT_LE(start.peak_deviation_v, 0.2);
  EXPECT_LE(start.peak_il_a, s.current_max_a + 0.01);  // its model is lossless: 0.1 mA over
  for (const EventMetrics* m : {&up, &down}) {
    ASSERT_TRUE(m->settling_0p2pct_s.has_value()) << event_label(*m);
    EXPECT_LE(*m->settling_0p2pct_s, 0.6e-3) << event_label(*m);
  }
  const double floor_v = one_period_late_floor_v(s, up.t_s);
  EXPECT_GT(floor_v, 4.0);
  EXPECT_NEAR(up.peak_deviation_v, floor_v, 0.02 * floor_v);
}

// toc-margin (toc.toml plus landing_margin_v = 0.07 V): coming from below, the surface aims
// 0.07 V low, so the partial period's early on-time no longer lifts the start-up's peak above
// Vref: on paper-900w no metric worse than toc's or pi-tuned's, the start-up at pi-tuned's
// peak. Where toc lands off its model (L 1.64 mH, C 151 uF, Vin 198.6 V) no limit cycle or
// offset: a margin kept, or a hand-over tested against Vref, chattered 0.2 V low there.
TEST(Toc, ALandingMarginTakesTheStartUpsPeakToPiTunedsWithoutAnOffset) {
  const Scenario nominal = load_scenario("paper-900w");
  const Evaluated margin = evaluate_baseline("toc-margin", nominal, {});
  ASSERT_EQ(margin.run.status, RunStatus::kOk) << margin.run.message;
  for (const char* baseline : {"toc", "pi-tuned"}) {
    const Comparison c =
        compare_metrics(margin.metrics, evaluate_baseline(baseline, nominal, {}).metrics);
    EXPECT_EQ(c.losses, 0) << c.summary(baseline);
  }
  EXPECT_LE(margin.metrics.events[0].peak_deviation_v,
            evaluate_baseline("toc", nominal, {}).metrics.events[0].peak_deviation_v - 0.05);
  const Scenario off = load_scenario(
      "paper-900w", {{"inductance_h", 1.637e-3}, {"capacitance_f", 151e-6}, {"vin_v", 198.6}});
  for (const EventMetrics& m : evaluate_baseline("toc-margin", off, {}).metrics.events) {
    EXPECT_FALSE(m.limit_cycle) << event_label(m) << " ripple " << m.ss_ripple_pp_v;
    EXPECT_FALSE(m.offset) << event_label(m) << " error " << m.ss_mean_error_v;
  }
}

// toc-identify (toc-margin with L and C identified, the start-up's wider margin and ramped
// hand-over, a -3 A valley floor): on a plant off its model (L +16 %, C -9 %, Vin 211 V)
// toc-margin's start-up lands on the model's ellipses and overshoots 1.8 V; the start-up's own
// rise gives the identifier L and C, so toc-identify's lands within 0.04 V, and it beats
// pi-tuned on every metric there. On the nominal plant it beats toc, toc-margin and pi-tuned on
// every metric of paper-900w.
TEST(Toc, IdentifyingLAndCLandsTheStartUpOffTheModel) {
  const Scenario off = load_scenario(
      "paper-900w", {{"inductance_h", 2.325e-3}, {"capacitance_f", 136.2e-6}, {"vin_v", 211.0}});
  const Evaluated identify = evaluate_baseline("toc-identify", off, {});
  const Evaluated margin = evaluate_baseline("toc-margin", off, {});
  ASSERT_EQ(identify.run.status, RunStatus::kOk) << identify.run.message;
  EXPECT_GT(margin.metrics.events[0].peak_deviation_v, 1.0);
  EXPECT_LT(identify.metrics.events[0].peak_deviation_v, 0.04);
  for (const EventMetrics& m : identify.metrics.events) {
    EXPECT_FALSE(m.limit_cycle) << event_label(m) << " ripple " << m.ss_ripple_pp_v;
    EXPECT_FALSE(m.offset) << event_label(m) << " error " << m.ss_mean_error_v;
    EXPECT_LE(m.peak_il_a, off.current_max_a + 0.05) << event_label(m);
  }
  EXPECT_EQ(compare_metrics(identify.metrics, margin.metrics).losses, 0);
  const Comparison off_pi =
      compare_metrics(identify.metrics, evaluate_baseline("pi-tuned", off, {}).metrics);
  EXPECT_TRUE(off_pi.beats_on_every_metric()) << off_pi.summary("pi-tuned");
  const Scenario nominal = load_scenario("paper-900w");
  const Evaluated on_model = evaluate_baseline("toc-identify", nominal, {});
  for (const char* baseline : {"toc", "toc-margin", "pi-tuned"}) {
    const Comparison n =
        compare_metrics(on_model.metrics, evaluate_baseline(baseline, nominal, {}).metrics);
    EXPECT_TRUE(n.beats_on_every_metric()) << n.summary(baseline);
  }
}

// toc-mcu on the MCU setup (one period of delay, ADC noise and errors, DPWM, dead time, Ron,
// ESR): it predicts across the delay and holds every event without a limit cycle, an offset
// or a current violation.
class TocOnMcu : public ::testing::TestWithParam<const char*> {};

TEST_P(TocOnMcu, HoldsEveryEventWithoutALimitCycleOrOffset) {
  const Scenario s = load_scenario(GetParam());
  ASSERT_EQ(s.platform.delay_periods, 1.0);
  const Evaluated e = evaluate_baseline("toc-mcu", s, {});
  ASSERT_EQ(e.run.status, RunStatus::kOk) << e.run.message;
  for (const EventMetrics& m : e.metrics.events) {
    EXPECT_FALSE(m.limit_cycle) << event_label(m) << " ripple " << m.ss_ripple_pp_v;
    EXPECT_FALSE(m.offset) << event_label(m) << " error " << m.ss_mean_error_v;
    EXPECT_FALSE(m.current_violation) << event_label(m) << " peak " << m.peak_il_a;
  }
  // Without the delay's prediction the same controller limit-cycles there.
  const std::vector<EventMetrics> blind = evaluate_baseline("toc", s, {}).metrics.events;
  EXPECT_TRUE(
      std::any_of(blind.begin(), blind.end(), [](const EventMetrics& m) { return m.limit_cycle; }));
}

INSTANTIATE_TEST_SUITE_P(Mcu, TocOnMcu, ::testing::Values("mcu-startup", "mcu-500w", "mcu-900w"),
                         scenario_param_name);

// A toc file's model is its own: a scenario's --set moves the plant, not what toc believes;
// its hand-over PI is a shipped one.
TEST(Toc, ItsFileKeepsItsModelAndNamesAShippedPi) {
  Scenario s = load_scenario("paper-900w", {{"inductance_h", 2.5e-3}});
  const ControllerFile f = load_controller_file(config::named_controller_path("toc"), s);
  EXPECT_EQ(f.kind, "toc");
  EXPECT_EQ(f.toc.inductance_h, 2e-3);
  EXPECT_EQ(f.toc.pi.kvp,
            load_controller_file(config::named_controller_path("pi-tuned"), s).pi.kvp);
  auto refused = [&](const std::string& text, const std::string& needle) {
    expect_refused(s, text, needle);
  };
  refused("kind = \"toc\"\nhandover = \"nope\"\n[toc]\n", "handover");
  refused("kind = \"toc\"\nhandover = \"pi-tuned\"\n", "toc");
  refused("kind = \"toc\"\nhandover = \"pi-tuned\"\n[toc]\ndelay_periods = 3\n", "delay_periods");
  refused("kind = \"toc\"\nhandover = \"pi-tuned\"\n[toc]\nload_gain = 0.0\n", "load_gain");
  refused("kind = \"toc\"\nhandover = \"pi-tuned\"\n[toc]\nlanding_margin_v = 2.0\n",
          "landing_margin_v");
}

TEST(ControllerFile, RoundTripsAndLoadsAsABaseline) {
  const Scenario s = load_scenario("paper-900w");
  const std::string path = ::testing::TempDir() + "/ctrl-roundtrip.toml";
  ControllerFile f;
  f.name = "mine";
  f.description = "a test";
  f.pi = s.pi;
  f.pi.kvp = 1.25;
  f.pi.kci = 321.5;
  write_controller_file(path, f, {"written by a test"});
  const ControllerFile g = load_controller_file(path, s);
  EXPECT_EQ(g.name, "mine");
  EXPECT_EQ(g.pi.kvp, 1.25);
  EXPECT_EQ(g.pi.kci, 321.5);
  EXPECT_EQ(g.pi.current_max_a, s.current_max_a);
  auto c = make_baseline("pi:" + path, s);
  EXPECT_EQ(c->name(), "mine");
  EXPECT_EQ(make_baseline("pi-tuned", s)->name(), "pi-tuned");
}

// Every shipped controller file is a baseline by its name, and a different controller.
TEST(ControllerFile, ShippedControllersLoadByName) {
  const Scenario s = load_scenario("paper-900w");
  const std::vector<std::string> names = named_controllers();
  ASSERT_NE(std::find(names.begin(), names.end(), "pi-tuned"), names.end());
  ASSERT_NE(std::find(names.begin(), names.end(), "pi-tuned-wide"), names.end());
  for (const std::string& n : names) {
    EXPECT_TRUE(is_baseline(n)) << n;
    EXPECT_EQ(make_baseline(n, s)->name(), n);
  }
  const Metrics a = evaluate_baseline("pi-tuned", s, {}).metrics;
  const Metrics b = evaluate_baseline("pi-tuned-wide", s, {}).metrics;
  EXPECT_NE(a.events[1].peak_deviation_v, b.events[1].peak_deviation_v);
  // A name cannot reach outside the controller folder.
  EXPECT_FALSE(is_baseline("../controllers/pi-tuned"));
  EXPECT_FALSE(is_baseline(""));
}

TEST(ControllerFile, MalformedFilesAndUnknownNamesAreRefusedNamingTheProblem) {
  const Scenario s = load_scenario("paper-900w");
  const std::string path = bad_file_path();
  auto refused = [&](const std::string& text, const std::string& needle) {
    expect_refused(s, text, needle);
  };
  refused("kind = \"pi\"\n", "pi");                         // no [pi] table
  refused("[pi]\nkvp = -1.0\n", "kvp");                     // negative gain
  refused("[pi]\nsoft_start_s = -1e-3\n", "soft_start_s");  // negative soft-start
  refused("[pi]\nkvp = 1.0\nbogus = 2\n", "bogus");         // unknown key
  refused("kind = \"mpc\"\n[pi]\nkvp = 1.0\n", "kind");     // unknown kind
  refused("[pi\nkvp = 1.0\n", path);                        // not TOML
  EXPECT_THROW(load_controller_file(path + ".missing", s), config::ConfigError);
  try {
    make_baseline("pid", s);
    ADD_FAILURE() << "accepted pid";
  } catch (const config::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("pi-tuned-wide"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(is_baseline("pid"));
  EXPECT_TRUE(is_baseline("pi:x.toml"));
}

}  // namespace
}  // namespace buckrl::eval
