#include "eval/baselines.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>

#include "config/toml_reader.hpp"

namespace buckrl::eval {
namespace {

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
                         [](const auto& info) {
                           std::string n = info.param;
                           for (char& c : n)
                             if (c == '-') c = '_';
                           return n;
                         });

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
  const std::string path = ::testing::TempDir() + "/ctrl-bad.toml";
  auto refused = [&](const std::string& text, const std::string& needle) {
    std::ofstream(path, std::ios::trunc) << text;
    try {
      load_controller_file(path, s);
      ADD_FAILURE() << "accepted: " << text;
    } catch (const config::ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  refused("kind = \"pi\"\n", "pi");                      // no [pi] table
  refused("[pi]\nkvp = -1.0\n", "kvp");                  // negative gain
  refused("[pi]\nkvp = 1.0\nbogus = 2\n", "bogus");      // unknown key
  refused("kind = \"mpc\"\n[pi]\nkvp = 1.0\n", "kind");  // unknown kind
  refused("[pi\nkvp = 1.0\n", path);                     // not TOML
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
