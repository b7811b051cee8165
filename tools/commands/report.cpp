// buckrl report --out DIR: the paper's evaluation as one HTML page (report/paper_report.hpp),
// its default run trained as `buckrl train` trains it: a learner and two actors over DDS.
#include <fmt/format.h>
#include <unistd.h>

#include <memory>

#include "config/toml_reader.hpp"
#include "report/paper_report.hpp"
#include "tools/commands.hpp"
#include "tools/launcher.hpp"

namespace buckrl::tools {

namespace {

struct ReportArgs {
  report::ReportOptions options;
  std::vector<std::string> runs;  // NAME=DIR
};

void train_over_dds(const report::RunSpec& spec, const std::string& config_path,
                    const std::string& dir, std::uint64_t steps, bool quiet) {
  LaunchOptions lo;
  lo.service.run_id = fmt::format("report-{}-{}", spec.name, ::getpid());
  lo.service.config = config_path;
  lo.service.sets = spec.sets;
  lo.service.sets.push_back(fmt::format("train.total_env_steps={}", steps));
  lo.run_dir = dir;
  lo.evaluate = false;
  lo.quiet = quiet;
  if (const int rc = launch_training(lo); rc != 0)
    throw std::runtime_error(
        fmt::format("report: training {} ended with {} (logs in {})", spec.name, rc, dir));
}

int run_report(ReportArgs& a) {
  report::ReportOptions& ro = a.options;
  for (const auto& kv : a.runs) {
    const auto eq = kv.find('=');
    if (eq == std::string::npos || eq == 0 || eq + 1 == kv.size())
      throw config::ConfigError(fmt::format("--runs {}: expected NAME=DIR", kv));
    ro.runs[kv.substr(0, eq)] = kv.substr(eq + 1);
  }
  ro.train = [quiet = ro.quiet](const report::RunSpec& spec, const std::string& config_path,
                                const std::string& dir, std::uint64_t steps) {
    train_over_dds(spec, config_path, dir, steps, quiet);
  };
  const report::ReportSummary r = report::write_report(ro);
  fmt::print("{}: {} of {} of the paper's claims reproduced, {:.0f} s\n", r.html, r.claims_held,
             r.claims, r.wall_s);
  return 0;
}

}  // namespace

Handler add_report(CLI::App& rp) {
  auto a = std::make_shared<ReportArgs>();
  report::ReportOptions& ro = a->options;
  rp.add_option("-o,--out", ro.out_dir, "output folder (report.html and its PNG files)")
      ->required();
  rp.add_option("--runs", a->runs,
                "NAME=DIR: take an existing run folder instead of training it (names: default, "
                "m8-n16, m16-n32, a1e-3-b1e-4)");
  rp.add_option("--steps", ro.steps, "env steps of each run trained here")->capture_default_str();
  rp.add_option("--grid", ro.grid, "heat-map cells per axis")->capture_default_str();
  rp.add_flag("-q,--quiet", ro.quiet, "no progress lines");
  return [a] { return run_report(*a); };
}

}  // namespace buckrl::tools
