#include "config/schema.hpp"

#include <gtest/gtest.h>

#include <array>
#include <sstream>
#include <string>

namespace buckrl::config {
namespace {

enum class Color { kRed, kBlue };
constexpr std::array<util::EnumName<Color>, 2> kColorNames{
    {{Color::kRed, "red"}, {Color::kBlue, "blue"}}};

struct Inner {
  double gain = 1.0;
};

struct Sample {
  double level_v = 5.0;
  int count = 3;
  std::uint64_t steps = 10;
  bool on = false;
  double trim = 0.0;
  std::vector<double> levels{0.25, 0.5};
  std::vector<int> widths{4, 8};
  Color color = Color::kRed;
  double blue_only = 2.0;
  Inner inner;
};

bool blue(const Sample& s) { return s.color == Color::kBlue; }

using W = Key<Sample>::Write;
const Key<Sample> kKeys[] = {
    {.name = "level_v",
     .member = &Sample::level_v,
     .unit = "V",
     .lo = 0,
     .hi = 10,
     .lo_open = true},
    {.name = "count", .member = &Sample::count, .lo = 1, .hi = 100},
    {.name = "steps", .member = &Sample::steps},
    {.name = "on", .member = &Sample::on},
    {.name = "trim", .member = &Sample::trim, .write = W::kIfSet},
    {.name = "levels", .member = &Sample::levels, .lo = 0, .hi = 1},
    {.name = "widths", .member = &Sample::widths, .lo = 1, .hi = 4096},
    {.name = "color", .member = enum_member<Sample, &Sample::color, kColorNames>()},
    {.name = "blue_only", .member = &Sample::blue_only, .applies = blue},
};
const Key<Inner> kInnerKeys[] = {{.name = "gain", .member = &Inner::gain, .lo = 0}};

Sample read(const std::string& text) {
  const toml::table t = toml::parse(text);
  TableReader r(t, "s.toml", "sec");
  Sample s;
  read_keys(r, s, std::span<const Key<Sample>>(kKeys));
  read_keys(r, s.inner, std::span<const Key<Inner>>(kInnerKeys), "inner_");
  r.finish();
  return s;
}

std::string error_of(const std::string& text) {
  try {
    read(text);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

std::string write(const Sample& s) {
  toml::table t;
  write_keys(t, s, std::span<const Key<Sample>>(kKeys));
  write_keys(t, s.inner, std::span<const Key<Inner>>(kInnerKeys), "inner_");
  std::ostringstream os;
  os << t;
  return os.str();
}

TEST(Schema, ReadsEveryKindOfMemberAndKeepsDefaultsForAbsentKeys) {
  const Sample s = read(
      "level_v = 2.5\ncount = 7\nsteps = 9000000000\non = true\nlevels = [0.0, 1.0]\n"
      "widths = [16]\ncolor = 'blue'\nblue_only = 3.0\ninner_gain = 4.0\n");
  EXPECT_EQ(s.level_v, 2.5);
  EXPECT_EQ(s.count, 7);
  EXPECT_EQ(s.steps, 9'000'000'000u);
  EXPECT_TRUE(s.on);
  EXPECT_EQ(s.trim, 0.0);
  EXPECT_EQ(s.levels, (std::vector<double>{0.0, 1.0}));
  EXPECT_EQ(s.widths, std::vector<int>{16});
  EXPECT_EQ(s.color, Color::kBlue);
  EXPECT_EQ(s.blue_only, 3.0);
  EXPECT_EQ(s.inner.gain, 4.0);
  EXPECT_EQ(read("").count, 3);
}

TEST(Schema, WritesWhatItReadsBack) {
  Sample s = read("level_v = 2.5\ncolor = 'blue'\ntrim = 0.5\nwidths = [2, 3]\n");
  const std::string text = write(s);
  EXPECT_EQ(write(read(text)), text);
  EXPECT_NE(text.find("inner_gain = 1"), std::string::npos) << text;
  s.trim = 0.0;  // kIfSet: left out when unset
  EXPECT_EQ(write(s).find("trim"), std::string::npos);
  s.color = Color::kRed;  // blue_only does not apply
  EXPECT_EQ(write(s).find("blue_only"), std::string::npos);
}

TEST(Schema, RefusesOutOfRangeValuesNamingKeyRangeAndValue) {
  EXPECT_NE(error_of("level_v = 0.0\n").find("sec.level_v: must be in (0, 10], got 0"),
            std::string::npos)
      << error_of("level_v = 0.0\n");
  EXPECT_NE(error_of("level_v = nan\n").find("sec.level_v"), std::string::npos);
  EXPECT_NE(error_of("count = 0\n").find("sec.count: must be in [1, 100], got 0"),
            std::string::npos);
  EXPECT_NE(error_of("steps = -1\n").find("sec.steps: must be >= 0, got -1"), std::string::npos);
  EXPECT_NE(error_of("levels = [0.5, 1.5]\n").find("sec.levels: must be in [0, 1], got 1.5"),
            std::string::npos);
  EXPECT_NE(error_of("widths = [2.5]\n").find("sec.widths: 2.5 is not an integer"),
            std::string::npos);
  EXPECT_NE(error_of("color = 'green'\n")
                .find("sec.color: expected \"red\" or \"blue\", got "
                      "\"green\""),
            std::string::npos);
  EXPECT_NE(error_of("inner_gain = -1.0\n").find("sec.inner_gain: must be >= 0"),
            std::string::npos);
}

TEST(Schema, AKeyThatDoesNotApplyIsUnknown) {
  EXPECT_NE(error_of("blue_only = 1.0\n").find("blue_only"), std::string::npos);
  EXPECT_EQ(error_of("color = 'blue'\nblue_only = 1.0\n"), "");
}

TEST(Schema, IntervalText) {
  EXPECT_EQ((Interval{0, 1, false, true}).text(), "in [0, 1)");
  EXPECT_EQ((Interval{0, kInf, true, false}).text(), "> 0");
  EXPECT_EQ((Interval{-kInf, 1e8, false, false}).text(), "<= 1e+08");
  EXPECT_FALSE((Interval{0, 1, true, false}).contains(0.0));
  EXPECT_TRUE((Interval{0, 1, true, false}).contains(1.0));
  EXPECT_FALSE((Interval{}).contains(kInf));
}

TEST(Schema, DescribesEveryKey) {
  const std::string d = describe_keys("sec", std::span<const Key<Sample>>(kKeys));
  for (const auto& k : kKeys) EXPECT_NE(d.find(std::string("sec.") + k.name), std::string::npos);
  EXPECT_NE(d.find("\"red\" or \"blue\""), std::string::npos);
  EXPECT_NE(d.find("in (0, 10]"), std::string::npos);
}

}  // namespace
}  // namespace buckrl::config
