// End-to-end benchmark of the training target: runs the real `buckrl train` (one
// learner and two actor processes over Cyclone DDS on loopback, the default config) several
// times, times each run, and scores its best.ckpt against the Table II PI on paper-900w with
// eval::compare_metrics, and against the strongest baseline (eval::kStrongestBaseline) on
// paper-startup, paper-500w and paper-900w. Prints each run (both verdicts, the start-up's
// peak inductor current, the wall time) and the ratio of the median wall time to the 5-minute
// target; and what learning adds: the policy against each law it supervises, held
// (train::held_laws), over the 3 scenarios.
//
//   buckrl-bench-train [--runs N] [--steps TRANSITIONS] [--keep DIR] [--config FILE]
// --config FILE trains on that run config and scores on the paper scenarios as it models them
// (mcu.toml: on its parasitics and platform, so mcu-startup, mcu-500w, mcu-900w) against its
// train.strongest_baseline.
// --keep DIR leaves each run's folder (DIR/0, DIR/1, ...: best.ckpt, curves.csv, learner.log)
// for further study; by default they go to a temporary folder that is removed.
#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "config/paths.hpp"
#include "config/run_config.hpp"
#include "eval/baselines.hpp"
#include "eval/report.hpp"
#include "eval/scenario.hpp"
#include "train/policy_io.hpp"
#include "train/selector.hpp"
#include "train/trainer.hpp"

using namespace buckrl;
namespace fs = std::filesystem;

namespace {

constexpr double kTargetS = 300.0;

struct RunResult {
  double wall_s = 0.0;
  bool ok = false;
  eval::Comparison versus;   // the Table II PI, paper-900w
  int strongest_beaten = 0;  // paper scenarios where it beats the strongest baseline
  int strongest_losses = 0, strongest_wins = 0;  // over the 3 paper scenarios together
  int load_steps_won = 0;  // load-step scenarios with a win and no loss against it
  std::string strongest_lost;
  double startup_peak_il_a = 0.0;
  // What learning adds: per law the policy supervises (train::held_laws), its name and the
  // metrics the policy wins and loses against it over the 3 paper scenarios.
  struct AgainstLaw {
    std::string name;
    int wins = 0, losses = 0;
  };
  std::vector<AgainstLaw> laws;
};

// Adds the policy's verdict against each held law on scenario `p` to `r.laws`.
void score_against_laws(const eval::Scenario& p, const eval::Metrics& m,
                        const std::vector<std::unique_ptr<rl::DqnPolicy>>& laws, RunResult& r) {
  r.laws.resize(laws.size());
  for (std::size_t k = 0; k < laws.size(); ++k) {
    const eval::Comparison v = eval::compare_metrics(m, eval::evaluate(p, *laws[k], {}).metrics);
    r.laws[k].name = laws[k]->name();
    r.laws[k].wins += v.wins;
    r.laws[k].losses += v.complete ? v.losses : static_cast<int>(v.metrics.size()) + 1;
  }
}

RunResult one_run(const fs::path& dir, long steps, const std::string& config_path,
                  const config::RunConfig& c) {
  const std::string cmd = fmt::format(
      "{} train -q --run-dir {}{} --set train.total_env_steps={} > {}/train.log 2>&1", BUCKRL_BIN,
      dir.string(), config_path.empty() ? "" : " --config " + config_path, steps, dir.string());
  RunResult r;
  const auto t0 = std::chrono::steady_clock::now();
  r.ok = std::system(cmd.c_str()) == 0;
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (!r.ok) return r;
  auto policy = train::load_policy((dir / "best.ckpt").string());
  const auto laws = train::held_laws((dir / "best.ckpt").string());
  for (const std::string& name : train::paper_scenarios()) {
    const eval::Scenario p = train::with_run_effects(eval::load_scenario(name), c);
    const eval::Metrics m = eval::evaluate(p, *policy, {}).metrics;
    score_against_laws(p, m, laws, r);
    if (name == "paper-900w") {
      r.versus = eval::compare_metrics(m, eval::evaluate_pi(p, {}).metrics);
      r.startup_peak_il_a = m.events.front().peak_il_a;
    }
    const eval::Comparison v = eval::compare_metrics(
        m, eval::evaluate_baseline(c.train.strongest_baseline, p, {}).metrics);
    r.strongest_losses += v.complete ? v.losses : static_cast<int>(v.metrics.size()) + 1;
    r.strongest_wins += v.wins;
    if (name != "paper-startup" && v.complete && v.losses == 0 && v.wins > 0) ++r.load_steps_won;
    if (v.beats_on_every_metric())
      ++r.strongest_beaten;
    else
      r.strongest_lost +=
          fmt::format("{}{} loses {}", r.strongest_lost.empty() ? "" : "; ", name, v.losses);
  }
  return r;
}

struct Args {
  int runs = 3;
  long steps = 3'000'000;
  std::string keep, config_path;
};

// False (with a message on stderr) on a bad command line.
bool parse(int argc, char** argv, Args& a) {
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string o = argv[i];
    if (o == "--runs")
      a.runs = std::atoi(argv[i + 1]);
    else if (o == "--steps")
      a.steps = std::atol(argv[i + 1]);
    else if (o == "--keep")
      a.keep = argv[i + 1];
    else if (o == "--config")
      a.config_path = argv[i + 1];
    else {
      fmt::print(stderr,
                 "buckrl-bench-train: unknown option {} (--runs N, --steps T, --keep DIR, "
                 "--config FILE)\n",
                 o);
      return false;
    }
  }
  if (argc % 2 == 0 || a.runs < 1 || a.steps < 1) {
    fmt::print(stderr,
               "usage: buckrl-bench-train [--runs N >= 1] [--steps TRANSITIONS >= 1] [--keep "
               "DIR] [--config FILE]\n");
    return false;
  }
  return true;
}

struct Totals {
  int beats = 0, beats_strongest = 0, beats_strongest_overall = 0, meets_item5 = 0;
};

void report_run(int k, const RunResult& r, const std::string& baseline, Totals& t) {
  t.beats += r.versus.beats_on_every_metric() ? 1 : 0;
  t.beats_strongest += r.strongest_beaten == 3 ? 1 : 0;
  const bool overall = r.strongest_losses == 0 && r.strongest_wins > 0;
  t.beats_strongest_overall += overall ? 1 : 0;
  // No metric lost on the three and both load-step scenarios won (issue 20, item 5).
  const bool item5 = r.strongest_losses == 0 && r.load_steps_won == 2;
  t.meets_item5 += item5 ? 1 : 0;
  fmt::print("  run {}: {:.1f} s wall, start-up peak iL {:.1f} A, paper-900w: {}\n", k, r.wall_s,
             r.startup_peak_il_a, r.versus.summary("PI"));
  fmt::print(
      "         against {}: beats it on every metric of {} of 3 scenarios{}{}; over the three, {} "
      "better and {} worse: {}; both load steps won with no loss: {}\n",
      baseline, r.strongest_beaten, r.strongest_lost.empty() ? "" : ": ", r.strongest_lost,
      r.strongest_wins, r.strongest_losses,
      overall ? "beats it (no metric worse)" : "does not beat it", item5 ? "yes" : "no");
  for (const auto& law : r.laws)
    fmt::print("         what learning adds, against its law {} held: {} better, {} worse\n",
               law.name, law.wins, law.losses);
}

}  // namespace

int main(int argc, char** argv) {
  Args a;
  if (!parse(argc, argv, a)) return 2;
  const config::RunConfig c = config::load_run_config(
      a.config_path.empty() ? config::default_config_path() : a.config_path);
  const std::string& baseline = c.train.strongest_baseline;
  const fs::path root =
      a.keep.empty() ? fs::temp_directory_path() / fmt::format("buckrl-bench-train-{}", ::getpid())
                     : fs::path(a.keep);
  std::vector<double> walls;
  Totals t;
  fmt::print("buckrl train, {}, {} transitions, learner + 2 actors:\n",
             a.config_path.empty() ? "default config" : a.config_path, a.steps);
  for (int k = 0; k < a.runs; ++k) {
    const fs::path dir = root / std::to_string(k);
    fs::create_directories(dir);
    const RunResult r = one_run(dir, a.steps, a.config_path, c);
    if (!r.ok) {
      fmt::print("  run {}: buckrl train failed, see {}/train.log\n", k, dir.string());
      return 1;
    }
    walls.push_back(r.wall_s);
    report_run(k, r, baseline, t);
  }
  std::sort(walls.begin(), walls.end());
  const double median = walls[walls.size() / 2];
  fmt::print(
      "beats the PI on every metric of paper-900w in {} of {} runs; beats {} on every metric of "
      "each of the 3 scenarios in {} of {}, over the three together (no metric worse, one "
      "better) in {} of {}, and on both load steps with no metric worse anywhere in {} of {}; "
      "median wall time {:.1f} s = {:.1f} x under the {:.0f} s target\n",
      t.beats, a.runs, baseline, t.beats_strongest, a.runs, t.beats_strongest_overall, a.runs,
      t.meets_item5, a.runs, median, kTargetS / median, kTargetS);
  if (a.keep.empty()) fs::remove_all(root);
  return 0;
}
