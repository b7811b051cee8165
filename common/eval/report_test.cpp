#include "eval/report.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "control/pi.hpp"
#include "eval/baselines.hpp"

namespace buckrl::eval {
namespace {

namespace fs = std::filesystem;

sim::SimulatorOptions fast() {
  sim::SimulatorOptions o;
  o.integrator = sim::IntegratorKind::kRk4;
  o.observe_per_segment = 1;
  return o;
}

// The PI, the strongest baseline and an open-loop duty on the paper's 900 W step.
struct Runs {
  Scenario s = load_scenario("paper-900w");
  std::vector<Evaluated> results;
  Runs() {
    control::ConstantDuty open_loop(0.5);
    results = {evaluate_pi(s, fast()), evaluate_baseline(kStrongestBaseline, s, fast()),
               evaluate(s, open_loop, fast())};
  }
};

const Runs& runs() {
  static const Runs r;
  return r;
}

TEST(Report, TableHasARowPerControllerAndEvent) {
  const Runs& r = runs();
  const std::string t = format_table(r.s, r.results);
  for (const auto& e : r.results) EXPECT_NE(t.find(e.run.controller), std::string::npos) << t;
  EXPECT_GE(r.results[0].metrics.events.size(), 2u);
}

TEST(Report, VerdictsNameEachBaselineOncePerOtherController) {
  const Runs& r = runs();
  const std::string v = format_verdicts(r.results);
  const std::string duty = r.results[2].run.controller;
  // The open loop against the PI and against pi-tuned, and pi-tuned against the PI.
  EXPECT_NE(v.find(duty + ": "), std::string::npos) << v;
  EXPECT_NE(v.find("the PI"), std::string::npos) << v;
  EXPECT_NE(v.find(kStrongestBaseline), std::string::npos) << v;
  EXPECT_EQ(std::count(v.begin(), v.end(), '\n'), 3) << v;
  EXPECT_EQ(format_verdicts({r.results[2]}), "");  // no baseline ran: no verdict
}

TEST(Report, JsonCarriesScenarioPlantStatusMetricsAndVerdicts) {
  const Runs& r = runs();
  const nlohmann::json j = to_json(r.s, r.results);
  EXPECT_EQ(j["scenario"]["name"], "paper-900w");
  EXPECT_EQ(j["scenario"]["plant"]["topology"], "synchronous");
  ASSERT_EQ(j["results"].size(), 3u);
  EXPECT_EQ(j["results"][0]["status"], "ok");
  EXPECT_EQ(j["results"][2]["status"], to_string(r.results[2].run.status));
  for (std::size_t k = 0; k < 3; ++k)
    EXPECT_EQ(j["results"][k]["events"].size(), r.results[k].metrics.events.size());
  EXPECT_TRUE(j["results"][2]["versus"].contains("pi"));
  EXPECT_TRUE(j["results"][2]["versus"].contains(kStrongestBaseline));
  EXPECT_FALSE(j["results"][0]["versus"].contains("pi"));  // not against itself
  // A verdict in JSON agrees with compare_metrics.
  const Comparison c = compare_metrics(r.results[2].metrics, r.results[0].metrics);
  EXPECT_EQ(j["results"][2]["versus"]["pi"]["worse"], c.losses);
}

TEST(Report, PlotWritesAPngAndCsvWritesEveryTracePoint) {
  const Runs& r = runs();
  const fs::path dir = fs::path(::testing::TempDir()) / ("report_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  plot_runs((dir / "p.png").string(), r.s, r.results, {});
  std::ifstream png(dir / "p.png", std::ios::binary);
  char magic[4] = {};
  png.read(magic, 4);
  EXPECT_EQ(std::string(magic + 1, 3), "PNG");
  write_trace_csv((dir / "t.csv").string(), r.results[0].run);
  std::ifstream csv(dir / "t.csv");
  std::size_t lines = 0;
  for (std::string l; std::getline(csv, l);) ++lines;
  EXPECT_EQ(lines, r.results[0].run.trace.size() + 1);
  EXPECT_THROW(write_trace_csv((dir / "no" / "such" / "t.csv").string(), r.results[0].run),
               std::runtime_error);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace buckrl::eval
