#include "tools/progress.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <string>

namespace buckrl::tools {
namespace {

Progress halfway() {
  Progress p;
  p.done = 1'500'000;
  p.total = 3'000'000;
  p.in_per_s = 45'100;
  p.elapsed_s = 30.0;
  p.updates = 12'345;
  p.updates_per_s = 950;
  p.actors_alive = 2;
  p.actors = 2;
  p.mean_return = -1.234;
  p.loss = 0.0123;
  return p;
}

TEST(Progress, TheLineShowsABarPercentCountsRateAndEtaWithinTheWidth) {
  const std::string line = progress_line(halfway(), 100);
  EXPECT_LE(line.size(), 100u) << line;
  EXPECT_EQ(line.substr(0, 1), "[");
  EXPECT_NE(line.find(" 50%"), std::string::npos) << line;
  EXPECT_NE(line.find("1.5M/3M"), std::string::npos) << line;
  EXPECT_NE(line.find("45.1k/s"), std::string::npos) << line;
  EXPECT_NE(line.find("ETA 00:30"), std::string::npos) << line;  // 1.5 M left at 50 k/s
  EXPECT_NE(line.find("actors 2/2"), std::string::npos) << line;
  const auto hashes = line.find('-') - 1;  // half of the bar filled
  EXPECT_NEAR(static_cast<double>(hashes), (line.find(']') - 1) / 2.0, 1.0) << line;
}

TEST(Progress, ANarrowWidthDropsTheLeastImportantFieldsFirst) {
  for (int width : {40, 60, 80, 100, 160}) {
    const std::string line = progress_line(halfway(), width);
    EXPECT_LE(static_cast<int>(line.size()), width) << line;
    EXPECT_NE(line.find("ETA"), std::string::npos) << width << ": " << line;
  }
  EXPECT_EQ(progress_line(halfway(), 60).find("loss"), std::string::npos);
  EXPECT_NE(progress_line(halfway(), 160).find("loss"), std::string::npos);
}

TEST(Progress, CountsDurationsAndTheUnknownAreFormattedShort) {
  EXPECT_EQ(format_count(1'234'567), "1.23M");
  EXPECT_EQ(format_count(45'100), "45.1k");
  EXPECT_EQ(format_count(12), "12");
  EXPECT_EQ(format_duration(754), "12:34");
  EXPECT_EQ(format_duration(3723), "1:02:03");
  EXPECT_EQ(format_duration(-1), "--:--");
  Progress start;
  start.total = 100;
  EXPECT_NE(progress_line(start, 100).find("ETA --:--"), std::string::npos);
}

std::string written(int tty, void (*body)(ProgressDisplay&)) {
  char* buf = nullptr;
  std::size_t size = 0;
  std::FILE* f = open_memstream(&buf, &size);
  {
    ProgressDisplay d(f, tty);
    body(d);
  }
  std::fclose(f);
  std::string s(buf, size);
  std::free(buf);
  return s;
}

TEST(ProgressDisplay, ATerminalGetsOneLineRedrawnInPlace) {
  const std::string s = written(1, [](ProgressDisplay& d) {
    for (int i = 0; i < 20; ++i) {
      Progress p = halfway();
      p.elapsed_s = i * 1.0;
      d.update(p);
    }
    d.note("buckrl train: actor 1 restarted");
    Progress p = halfway();
    p.elapsed_s = 20.1;  // redrawn below the note at once
    d.update(p);
    d.finish();
  });
  EXPECT_EQ(std::count(s.begin(), s.end(), '\n'), 2) << s;  // the note, and the end
  EXPECT_GE(std::count(s.begin(), s.end(), '\r'), 19) << s;
  EXPECT_NE(s.find("\r\x1b[Kbuckrl train: actor 1 restarted\n"), std::string::npos) << s;
}

TEST(ProgressDisplay, ALogGetsAPlainLineEveryTenSeconds) {
  const std::string s = written(0, [](ProgressDisplay& d) {
    for (int i = 0; i <= 30; ++i) {
      Progress p = halfway();
      p.elapsed_s = i * 1.0;
      d.update(p);
    }
    d.finish();
  });
  EXPECT_EQ(std::count(s.begin(), s.end(), '\n'), 4) << s;  // at 0, 10, 20 and 30 s
  EXPECT_EQ(s.find('\r'), std::string::npos);
  EXPECT_EQ(s.find('\x1b'), std::string::npos);
  EXPECT_EQ(s.substr(0, 7), "00:00  ");
}

}  // namespace
}  // namespace buckrl::tools
