#include "eval/scenario.hpp"

#include <gtest/gtest.h>

#include <fstream>

#include "config/toml_reader.hpp"

namespace buckrl::eval {
namespace {

std::string write(const std::string& name, const std::string& text) {
  const std::string path = ::testing::TempDir() + "/" + name + ".toml";
  std::ofstream(path) << text;
  return path;
}

std::string error_of(const std::string& path, const Overrides& o = {}) {
  try {
    load_scenario(path, o);
  } catch (const config::ConfigError& e) {
    return e.what();
  }
  return "";
}

const char* kGood =
    "t_end_s = 0.2\n[[load]]\nt_s = 0.0\np_w = 300.0\n[[load]]\nt_s = 0.08\np_w = 900.0\n";

TEST(Scenario, EveryShippedScenarioLoads) {
  const auto names = list_scenarios();
  ASSERT_GE(names.size(), 3u);
  for (const auto& n : names) {
    const Scenario s = load_scenario(n);
    EXPECT_EQ(s.name, n);
    EXPECT_GT(s.t_end_s, 0.0);
  }
}

TEST(Scenario, PaperScenariosMatchThePaper) {
  const Scenario s = load_scenario("paper-900w");
  EXPECT_EQ(s.plant.vin_v, 200.0);
  EXPECT_EQ(s.plant.inductance_h, 2e-3);
  EXPECT_EQ(s.plant.capacitance_f, 150e-6);
  EXPECT_EQ(s.plant.switching_frequency_hz, 20e3);
  EXPECT_EQ(s.vref_v, 100.0);
  EXPECT_EQ(s.t_end_s, 0.2);
  EXPECT_EQ(s.load_w.value_at(0.05), 300.0);
  EXPECT_EQ(s.load_w.value_at(0.1), 900.0);
  EXPECT_EQ(s.load_w.value_at(0.15), 300.0);
  EXPECT_EQ(load_scenario("paper-500w").load_w.value_at(0.1), 500.0);
  EXPECT_EQ(s.pi.kvp, 0.33);
  EXPECT_EQ(s.pi.kci, 35.0);
}

TEST(Scenario, OverridesApplyAndAreValidated) {
  const std::string p = write("good", kGood);
  EXPECT_EQ(load_scenario(p, {{"inductance_h", 1e-3}}).plant.inductance_h, 1e-3);
  const std::string e = error_of(p, {{"inductance_h", -1.0}});
  EXPECT_NE(e.find("plant.inductance_h"), std::string::npos) << e;
  EXPECT_NE(error_of(p, {{"inductanse_h", 1.0}}).find("unknown key"), std::string::npos);
}

struct BadCase {
  const char* name;
  std::string text;
  const char* key;
  const char* reason;
};

void PrintTo(const BadCase& c, std::ostream* os) { *os << c.name; }

class BadScenario : public ::testing::TestWithParam<BadCase> {};

TEST_P(BadScenario, IsRefusedNamingFileKeyAndReason) {
  const BadCase& c = GetParam();
  const std::string path = write(c.name, c.text);
  const std::string e = error_of(path);
  EXPECT_NE(e.find(path), std::string::npos) << e;
  EXPECT_NE(e.find(c.key), std::string::npos) << e;
  EXPECT_NE(e.find(c.reason), std::string::npos) << e;
}

INSTANTIATE_TEST_SUITE_P(
    Cases, BadScenario,
    ::testing::Values(
        BadCase{"unknown", std::string(kGood) + "colour = 'red'\n", "colour", "unknown key"},
        BadCase{"missing", "[[load]]\nt_s = 0.0\np_w = 300.0\n", "t_end_s", "missing"},
        BadCase{"nonnumeric", std::string("t_end_s = 'long'\n"), "t_end_s", "expected a number"},
        BadCase{"negative_l", std::string(kGood) + "[plant]\ninductance_h = -2e-3\n",
                "plant.inductance_h", "must be in (0, 10], got -0.002"},
        BadCase{"nan_c", std::string(kGood) + "[plant]\ncapacitance_f = nan\n",
                "plant.capacitance_f", "NaN"},
        BadCase{"vin_low", std::string(kGood) + "[plant]\nvin_v = 90.0\n", "plant.vin_v",
                "must exceed vref_v"},
        BadCase{"late_step",
                "t_end_s = 0.1\n[[load]]\nt_s = 0.0\np_w = 1.0\n[[load]]\nt_s = 0.5\np_w = 2.0\n",
                "load[1].t_s", "after the end"},
        BadCase{"neg_power", "t_end_s = 0.1\n[[load]]\nt_s = 0.0\np_w = -300.0\n", "load",
                "negative"},
        BadCase{"huge_power", "t_end_s = 0.1\n[[load]]\nt_s = 0.0\np_w = 1e9\n", "load",
                "above 10 x Vin x current_max_a = 40000 W"},
        BadCase{"huge_vin", std::string(kGood) + "[[vin]]\nt_s = 0.01\nvin_v = 1e7\n", "vin",
                "above 100000 V"},
        BadCase{"huge_vref", "t_end_s = 0.1\nvref_v = 1e6\n[[load]]\nt_s = 0.0\np_w = 1.0\n",
                "vref_v", "must be in (0, 100000) V"},
        BadCase{"nominal_power", std::string(kGood) + "[nominal]\np_cpl_w = -5.0\n",
                "nominal.p_cpl_w", "must be in [0, 40000] W"},
        BadCase{"unordered",
                "t_end_s = 0.1\n[[load]]\nt_s = 0.0\np_w = 1.0\n[[load]]\nt_s = 0.05\np_w = "
                "2.0\n[[load]]\nt_s = 0.02\np_w = 2.0\n",
                "load", "not after"},
        BadCase{"bad_gain", std::string(kGood) + "[pi]\nkvp = -1.0\n", "pi.kvp", ">= 0"},
        BadCase{"syntax", std::string("t_end_s = = 1\n"), ":1:", "parsing"},
        BadCase{"platform_delay", std::string(kGood) + "[platform]\ndelay_periods = 2.0\n",
                "platform.delay_periods", "must be in [0, 1], got 2"},
        BadCase{"platform_range", std::string(kGood) + "[platform.vo]\nbits = 12\nmax = 0.0\n",
                "platform", "vo.max must exceed vo.min"},
        BadCase{"platform_key", std::string(kGood) + "[platform.il]\nbit = 12\n", "platform.il.bit",
                "unknown key"},
        BadCase{"platform_bits", std::string(kGood) + "[platform.vin]\nbits = 40\n",
                "platform.vin.bits", "must be in [0, 24], got 40"}),
    [](const auto& info) { return std::string(info.param.name); });

TEST(Scenario, UnknownNameListsKnownOnes) {
  const std::string e = error_of("no-such-scenario");
  EXPECT_NE(e.find("no-such-scenario"), std::string::npos);
  EXPECT_NE(e.find("paper-900w"), std::string::npos);
}

TEST(Scenario, WithPlantSwapsThePlantAndKeepsTheEvents) {
  const Scenario s = load_scenario("vin-step");
  sim::PlantParams p;
  p.vin_v = 210.0;
  p.inductance_h = 1.7e-3;
  p.capacitance_f = 130e-6;
  const Scenario t = with_plant(s, p);
  EXPECT_EQ(t.plant.inductance_h, 1.7e-3);
  EXPECT_EQ(t.plant.capacitance_f, 130e-6);
  EXPECT_EQ(t.vin_v.value_at(0.0), 210.0);
  EXPECT_EQ(t.vin_v.value_at(0.1), s.vin_v.value_at(0.1));  // the sag is kept
  EXPECT_EQ(t.load_w.steps().size(), s.load_w.steps().size());
  EXPECT_EQ(t.nominal.inductance_h, s.nominal.inductance_h);  // d1, d2 still against Table I
  EXPECT_EQ(t.pi.kvp, s.pi.kvp);
}

}  // namespace
}  // namespace buckrl::eval
