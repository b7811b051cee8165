#include "config/toml_reader.hpp"

#include <gtest/gtest.h>

#include "config/loaders.hpp"

namespace buckrl::config {
namespace {

toml::table parse(std::string_view text) { return toml::parse(text); }

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(TableReader, ReadsTypedValuesAndDefaults) {
  const auto t = parse("a = 1.5\nb = 2\nc = true\nd = 'x'\nr = [1, 2]\n[sub]\ne = 3.0\n");
  TableReader r(t, "f.toml", "");
  EXPECT_EQ(r.number("a", 0), 1.5);
  EXPECT_EQ(r.number("b", 0), 2.0);  // integers are numbers
  EXPECT_EQ(r.boolean("c", false), true);
  EXPECT_EQ(r.string("d", ""), "x");
  EXPECT_EQ(r.range("r", {0, 0}), (std::pair<double, double>{1, 2}));
  EXPECT_EQ(r.number("missing", 7.0), 7.0);
  TableReader sub = r.table("sub");
  EXPECT_EQ(sub.number("e", 0), 3.0);
  sub.finish();
  r.finish();
}

TEST(TableReader, UnknownKeyNamesFileAndKey) {
  const auto t = parse("[plant]\ninductanse_h = 1e-3\n");
  TableReader r(t, "cfg.toml", "");
  TableReader plant = r.table("plant");
  const std::string e = error_of([&] { read_plant(plant, {}); });
  EXPECT_NE(e.find("cfg.toml"), std::string::npos) << e;
  EXPECT_NE(e.find("plant.inductanse_h"), std::string::npos) << e;
  EXPECT_NE(e.find("unknown key"), std::string::npos) << e;
}

TEST(TableReader, NonNumericAndNanAreRefused) {
  const auto t = parse("a = 'ten'\nb = nan\n");
  TableReader r(t, "f.toml", "");
  EXPECT_NE(error_of([&] { r.number("a", 0); }).find("f.toml: a: expected a number"),
            std::string::npos);
  EXPECT_NE(error_of([&] { r.number("b", 0); }).find("b: is NaN"), std::string::npos);
}

TEST(TableReader, MissingRequiredKey) {
  const auto t = parse("");
  TableReader r(t, "f.toml", "x");
  EXPECT_EQ(error_of([&] { r.required_number("t_end_s"); }), "f.toml: x.t_end_s: is missing");
}

TEST(ReadPlant, RefusesNonPhysicalValues) {
  const auto t = parse("inductance_h = -2e-3\n");
  TableReader r(t, "p.toml", "plant");
  const std::string e = error_of([&] { read_plant(r, {}); });
  EXPECT_NE(e.find("plant.inductance_h"), std::string::npos) << e;
  EXPECT_NE(e.find("must be in (0, 10], got -0.002"), std::string::npos) << e;
}

TEST(ReadPlant, ParsesTopologyAndResistance) {
  const auto t = parse("topology = 'diode'\nload_resistance_ohm = 25\n");
  TableReader r(t, "p.toml", "plant");
  const sim::PlantParams p = read_plant(r, {});
  EXPECT_EQ(p.topology, sim::Topology::kDiode);
  EXPECT_EQ(p.load_resistance_ohm, 25.0);
  const auto bad = parse("topology = 'boost'\n");
  TableReader rb(bad, "p.toml", "plant");
  EXPECT_NE(error_of([&] { read_plant(rb, {}); }).find("plant.topology"), std::string::npos);
}

TEST(ReadRanges, RefusesInvertedRange) {
  const auto t = parse("inductance_h = [3e-3, 1e-3]\n");
  TableReader r(t, "c.toml", "randomize");
  EXPECT_NE(error_of([&] { read_ranges(r, {}, 300.0); }).find("randomize.inductance_h"),
            std::string::npos);
}

TEST(ParseFile, SyntaxErrorHasLineAndColumn) {
  const std::string path = ::testing::TempDir() + "/bad.toml";
  {
    std::FILE* f = std::fopen(path.c_str(), "w");
    std::fputs("a = 1\nb = = 2\n", f);
    std::fclose(f);
  }
  const std::string e = error_of([&] { parse_file(path); });
  EXPECT_NE(e.find(path + ":2:"), std::string::npos) << e;
}

}  // namespace
}  // namespace buckrl::config
