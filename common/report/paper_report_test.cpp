#include "report/paper_report.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "config/toml_reader.hpp"
#include "util/test_files.hpp"
namespace buckrl::report {
namespace {

namespace fs = std::filesystem;
using util::slurp;
using util::temp_dir;

// At a tiny budget (the policies are barely trained, so claims may fail): every section,
// figure and claim is there, and a second report takes the first one's runs instead of
// training again.
TEST(Report, WritesEveryFigureAndClaimAndReusesRuns) {
  ReportOptions o;
  o.out_dir = temp_dir("report");
  o.steps = 30'000;
  o.grid = 2;
  o.quiet = true;
  const ReportSummary s = write_report(o);
  const std::string html = slurp(s.html);
  for (const char* want : {"Fig. 4", "Fig. 5", "Figs. 6-7", "Figs. 8-9", "paper-500w", "paper-900w",
                           "Training", "Robustness", "time-optimal bound", "pi-tuned", "reproduced",
                           "Sim to real", "mcu-500w", "pi-tuned-mcu", "dqn-mcu", "Against toc"})
    EXPECT_NE(html.find(want), std::string::npos) << want;
  for (const auto& img : s.images) {
    EXPECT_GT(fs::file_size(fs::path(o.out_dir) / img), 1000u) << img;
    EXPECT_NE(html.find("src='" + img + "'"), std::string::npos) << img;
  }
  EXPECT_EQ(s.claims, 5);
  EXPECT_GE(s.claims_held, 0);
  EXPECT_LE(s.claims_held, s.claims);

  ReportOptions again = o;
  again.out_dir = temp_dir("report2");
  for (const auto& r : report_runs())
    again.runs[r.name] = (fs::path(o.out_dir) / "runs" / r.name).string();
  const ReportSummary t = write_report(again);
  EXPECT_FALSE(fs::exists(fs::path(again.out_dir) / "runs"));  // nothing trained
  EXPECT_NE(slurp(t.html).find("taken from"), std::string::npos);
  EXPECT_EQ(t.claims_held, s.claims_held);  // the same runs, the same verdicts
}

TEST(Report, RefusesUnknownRunsAndFoldersWithoutACheckpoint) {
  ReportOptions o;
  o.out_dir = temp_dir("report_bad");
  o.runs["m99"] = "/tmp";
  EXPECT_THROW(write_report(o), config::ConfigError);
  o.runs = {{"default", "/nonexistent-run"}};
  try {
    write_report(o);
    FAIL() << "no throw";
  } catch (const config::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("best.ckpt"), std::string::npos) << e.what();
  }
  o.runs.clear();
  o.grid = 0;
  EXPECT_THROW(write_report(o), config::ConfigError);
}

}  // namespace
}  // namespace buckrl::report
