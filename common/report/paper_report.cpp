#include "report/paper_report.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <tuple>

#include "config/run_config.hpp"
#include "config/toml_reader.hpp"
#include "controllers/registry.hpp"
#include "eval/baselines.hpp"
#include "eval/compare.hpp"
#include "eval/metrics.hpp"
#include "eval/report.hpp"
#include "eval/scenario.hpp"
#include "rl/checkpoint.hpp"
#include "train/trainer.hpp"

namespace buckrl::report {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

std::vector<RunSpec> report_runs() {
  return {{"default", "buckrl's MDP (the default config)", "default.toml", {}},
          {"paper",
           "the paper's MDP: M=4, N=P=8, alpha=1e-2, beta=1e-3 (its choice)",
           "paper.toml",
           {},
           true},
          {"paper-m8-n16",
           "the paper's MDP, M=8, N=P=16",
           "paper.toml",
           {"network.hidden=[8,16]"},
           true},
          {"paper-m16-n32",
           "the paper's MDP, M=16, N=P=32",
           "paper.toml",
           {"network.hidden=[16,32]"},
           true},
          {"paper-a1e-3-b1e-4",
           "the paper's MDP, alpha=1e-3, beta=1e-4",
           "paper.toml",
           {"reward.alpha=1e-3", "reward.beta=1e-4"},
           true},
          {"mcu",
           "buckrl's MDP trained with the MCU effects randomized per episode (mcu.toml)",
           "mcu.toml",
           {}}};
}

namespace {

struct Run {
  RunSpec spec;
  std::string dir, source;
  std::uint64_t updates = 0;
  double train_s = 0.0;
};

std::string esc(const std::string& s) {
  std::string o;
  for (char c : s) {
    if (c == '<')
      o += "&lt;";
    else if (c == '>')
      o += "&gt;";
    else if (c == '&')
      o += "&amp;";
    else
      o += c;
  }
  return o;
}

std::string ms(const std::optional<double>& t) {
  return t ? fmt::format("{:.2f} ms", *t * 1e3) : "never";
}

class Progress {
 public:
  explicit Progress(bool quiet) : quiet_(quiet) {}
  void say(const std::string& what) const {
    if (!quiet_)
      fmt::print(stderr, "buckrl report [{:5.0f} s] {}\n",
                 std::chrono::duration<double>(Clock::now() - t0_).count(), what);
  }
  double elapsed() const { return std::chrono::duration<double>(Clock::now() - t0_).count(); }

 private:
  bool quiet_;
  Clock::time_point t0_ = Clock::now();
};

// The paper's claims, each with buckrl's measurement and whether it holds.
struct Claim {
  std::string figure, paper, measured;
  bool holds = false;
  std::string criterion;  ///< What "reproduced" was taken to mean.
};

std::string claims_table(const std::vector<Claim>& cs) {
  std::string h =
      "<table><tr><th>figure</th><th>the paper</th><th>buckrl measures</th><th>taken as "
      "reproduced when</th><th></th></tr>\n";
  for (const auto& c : cs)
    h +=
        fmt::format("<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td class='{}'>{}</td></tr>\n",
                    esc(c.figure), esc(c.paper), esc(c.measured), esc(c.criterion),
                    c.holds ? "ok" : "no", c.holds ? "reproduced" : "not reproduced");
  return h + "</table>\n";
}

// Per controller and event of `s`: peak deviation beside the time-optimal bound, settling,
// steady error, ripple, peak current beside the rating.
std::string metrics_table(const std::vector<eval::Evaluated>& rs) {
  std::string h =
      "<table><tr><th>controller</th><th>event</th><th>peak |vo-Vref|</th><th>time-optimal "
      "bound</th><th>peak / bound</th><th>settling 1 %</th><th>settling 0.2 %</th><th>steady "
      "error</th><th>ripple</th><th>peak iL / allowed</th></tr>\n";
  for (const auto& r : rs)
    for (const auto& e : r.metrics.events) {
      if (!e.reached) continue;
      h += fmt::format(
          "<tr><td>{}</td><td>{}</td><td>{:.3f} V</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td>"
          "<td>{:+.3f} V</td><td>{:.3f} V{}</td><td>{:.1f} / {:.1f} A{}</td></tr>\n",
          esc(r.run.controller), esc(eval::event_label(e)), e.peak_deviation_v,
          e.bound_v ? fmt::format("{:.3f} V", *e.bound_v)
                    : (e.rise_bound_s ? "rise " + ms(e.rise_bound_s) : "-"),
          e.bound_ratio ? fmt::format("{:.2f}", *e.bound_ratio) : "-", ms(e.settling_1pct_s),
          ms(e.settling_0p2pct_s), e.ss_mean_error_v, e.ss_ripple_pp_v,
          e.limit_cycle ? " (limit cycle)" : "", e.peak_il_a, e.il_allowed_a,
          e.current_violation ? " (over)" : "");
    }
  return h + "</table>\n";
}

const eval::EventMetrics* event(const eval::Evaluated& r, const std::string& kind, int nth = 0) {
  for (const auto& e : r.metrics.events)
    if (e.kind == kind && e.reached && nth-- == 0) return &e;
  return nullptr;
}

// Largest |vo - Vref| (V) from t0_s to the end of the run.
double max_deviation_after(const eval::Evaluated& r, double t0_s, double vref_v) {
  double m = 0.0;
  for (const auto& p : r.run.trace)
    if (p.t_s >= t0_s) m = std::max(m, std::fabs(p.vo_v - vref_v));
  return m;
}

eval::Evaluated evaluate_policy(const Run& run, const eval::Scenario& s, const std::string& name) {
  auto p =
      controllers::make_controller("dqn:" + (fs::path(run.dir) / "best.ckpt").string(), s, name);
  return eval::evaluate(s, *p, {});
}

// Verdict classes of a heat-map cell (the colour), worst first.
enum Cell { kStopped = 0, kLoses = 1, kMixed = 2, kTies = 3, kBeats = 4 };
int classify(const eval::Comparison& c) {
  if (!c.complete) return kStopped;
  if (c.losses == 0) return c.wins > 0 ? kBeats : kTies;
  return c.wins > 0 ? kMixed : kLoses;
}

std::string faults(const eval::Metrics& m) {
  bool lc = false, off = false, cur = false;
  for (const auto& e : m.events) {
    lc = lc || e.limit_cycle;
    off = off || e.offset;
    cur = cur || e.current_violation;
  }
  std::string s;
  if (lc) s += "LC ";
  if (off) s += "OFF ";
  if (cur) s += "I ";
  if (!m.complete) s += "STOP ";
  return s.empty() ? "-" : s.substr(0, s.size() - 1);
}

struct HeatMap {
  std::string png, caption;
};

// One baseline's map while the grid is evaluated: the gnuplot data file and the tallies.
struct MapTally {
  std::string baseline, file;
  std::ofstream data;
  int counts[5] = {0, 0, 0, 0, 0}, policy_faults = 0, baseline_faults = 0;
};

struct GridAxes {
  int n;
  double x0, x1, y0, y1;
  std::string xlabel, ylabel;
  double xscale, yscale;
};

// The tally's map: the png drawn with gnuplot from its data file, and the caption.
HeatMap draw_heat_map(MapTally& t, const GridAxes& g, const fs::path& out) {
  t.data.close();
  const fs::path data = out / (t.file + ".dat");
  const double dx = g.n > 1 ? (g.x1 - g.x0) * g.xscale / (g.n - 1) : 1.0;
  const double dy = g.n > 1 ? (g.y1 - g.y0) * g.yscale / (g.n - 1) : 1.0;
  std::string gp;
  gp += "set terminal pngcairo size 760,640 font 'Sans,11'\n";
  gp += fmt::format("set output '{}'\n", (out / (t.file + ".png")).string());
  gp += fmt::format("set xlabel '{}'\nset ylabel '{}'\n", g.xlabel, g.ylabel);
  gp += fmt::format("set xrange [{}:{}]\nset yrange [{}:{}]\n", g.x0 * g.xscale - dx / 2,
                    g.x1 * g.xscale + dx / 2, g.y0 * g.yscale - dy / 2, g.y1 * g.yscale + dy / 2);
  gp += "set cbrange [-0.5:4.5]\nset palette maxcolors 5\n";
  gp += "set palette defined (0 '#444444', 1 '#d62728', 2 '#ffbf3f', 3 '#bbbbbb', 4 '#2ca02c')\n";
  gp += "set cbtics ('stopped' 0, 'loses' 1, 'mixed' 2, 'ties' 3, 'beats' 4)\n";
  gp += fmt::format("set title 'buckrl default policy vs {} on paper-900w'\n", t.baseline);
  gp += fmt::format(
      "plot '{0}' using 1:2:3 with image notitle, '{0}' using 1:2:4 with labels font ',9' "
      "notitle\n",
      data.string());
  eval::run_gnuplot((out / (t.file + ".gp")).string(), gp, (out / (t.file + ".png")).string());
  fs::remove(data);
  HeatMap h;
  h.png = t.file + ".png";
  h.caption = fmt::format(
      "{} plants: beats {} on every metric on {}, ties {}, mixed (some metrics better, some worse) "
      "{}, loses {}, stopped {}. Marks are the policy's faults: LC limit cycle (steady ripple "
      "above "
      "{:g} x the PWM floor), OFF offset (|steady error| above {:g} V), I current above the "
      "rating, STOP run ended early; the policy has some on {} plants, {} on {}.",
      g.n * g.n, t.baseline, t.counts[kBeats], t.counts[kTies], t.counts[kMixed], t.counts[kLoses],
      t.counts[kStopped], eval::kLimitCycleRatio, eval::kOffsetV, t.policy_faults, t.baseline,
      t.baseline_faults);
  return h;
}

// The policy against each of `baselines` (name, file) on paper-900w over a grid: x and y from
// `set(s, x, y)`. The policy runs once per plant, whatever the number of baselines.
template <class Set>
std::vector<HeatMap> heat_maps(const Run& run,
                               const std::vector<std::pair<std::string, std::string>>& baselines,
                               const fs::path& out, const GridAxes& g, Set set,
                               const Progress& progress) {
  const eval::Scenario base = eval::load_scenario("paper-900w");
  auto policy =
      controllers::make_controller("dqn:" + (fs::path(run.dir) / "best.ckpt").string(), base);
  std::vector<MapTally> tallies(baselines.size());
  for (std::size_t k = 0; k < baselines.size(); ++k) {
    tallies[k].baseline = baselines[k].first;
    tallies[k].file = baselines[k].second;
    tallies[k].data.open(out / (tallies[k].file + ".dat"));
  }
  for (int i = 0; i < g.n; ++i)
    for (int j = 0; j < g.n; ++j) {
      const double x = g.n == 1 ? g.x0 : g.x0 + (g.x1 - g.x0) * i / (g.n - 1);
      const double y = g.n == 1 ? g.y0 : g.y0 + (g.y1 - g.y0) * j / (g.n - 1);
      const eval::Scenario s = set(base, x, y);
      const eval::Metrics mp = eval::evaluate(s, *policy, {}).metrics;
      const std::string fp = faults(mp);
      for (MapTally& t : tallies) {
        const eval::Metrics mb = eval::evaluate_baseline(t.baseline, s, {}).metrics;
        const int c = classify(eval::compare_metrics(mp, mb));
        ++t.counts[c];
        t.policy_faults += fp != "-";
        t.baseline_faults += faults(mb) != "-";
        t.data << fmt::format("{:.6g} {:.6g} {} \"{}\"\n", x * g.xscale, y * g.yscale, c,
                              fp == "-" ? "" : fp);
      }
    }
  std::vector<HeatMap> maps;
  for (MapTally& t : tallies) {
    progress.say(fmt::format("heat map {} done ({} plants)", t.file, g.n * g.n));
    maps.push_back(draw_heat_map(t, g, out));
  }
  return maps;
}

std::string curves_plot(const std::vector<Run>& runs, const fs::path& out) {
  std::string gp = "set terminal pngcairo size 1200,520 font 'Sans,11'\n";
  gp += fmt::format("set output '{}'\n", (out / "training.png").string());
  gp += "set datafile separator ','\nset key bottom right\nset grid lc rgb '#dddddd'\n";
  gp += "set multiplot layout 1,2\nset xlabel 'env steps'\nset ylabel 'mean episode return'\n";
  auto plot = [&](int column) {
    std::string p = "plot ";
    for (std::size_t i = 0; i < runs.size(); ++i)
      p += fmt::format("{}'{}' using 1:{} every ::1 with lines lw 2 title '{}'", i ? ", " : "",
                       (fs::path(runs[i].dir) / "curves.csv").string(), column, runs[i].spec.name);
    return p + "\n";
  };
  gp += plot(9);
  gp += "set ylabel 'TD loss'\nset logscale y\n";
  gp += plot(6);
  gp += "unset multiplot\n";
  eval::run_gnuplot((out / "training.gp").string(), gp, (out / "training.png").string());
  return "training.png";
}

std::string page_start() {
  return R"(<!DOCTYPE html>
<html><head><meta charset="utf-8"><title>buckrl: the paper's evaluation, reproduced</title>
<style>
body{font-family:sans-serif;max-width:1250px;margin:2em auto;color:#222;line-height:1.4}
table{border-collapse:collapse;margin:0.6em 0 1.2em;font-size:0.9em}
td,th{border:1px solid #ccc;padding:3px 8px;text-align:left}th{background:#f3f3f3}
td.ok{background:#d9f2d9}td.no{background:#f8d7d7}img{max-width:100%;border:1px solid #eee}
.note{color:#555;font-size:0.9em}
</style></head><body>
)";
}

std::string run_names(const std::vector<RunSpec>& specs) {
  std::string names;
  for (const auto& s : specs) names += (names.empty() ? "" : ", ") + s.name;
  return names;
}

// Refuses bad options and --runs entries before anything trains or any folder is made.
void check_options(const ReportOptions& o, const std::vector<RunSpec>& specs) {
  if (o.out_dir.empty()) throw config::ConfigError("report: --out DIR is required");
  if (o.grid < 1 || o.grid > 40) throw config::ConfigError("report: --grid must be in [1, 40]");
  if (o.steps < 20'000) throw config::ConfigError("report: --steps must be at least 20000");
  for (const auto& [name, dir] : o.runs) {
    if (std::none_of(specs.begin(), specs.end(), [&](const auto& s) { return s.name == name; }))
      throw config::ConfigError(
          fmt::format("report --runs {}={}: unknown run (one of {})", name, dir, run_names(specs)));
    if (!fs::is_regular_file(fs::path(dir) / "best.ckpt") ||
        !fs::is_regular_file(fs::path(dir) / "curves.csv"))
      throw config::ConfigError(
          fmt::format("report --runs {}={}: no best.ckpt and curves.csv there", name, dir));
  }
}

// Trains run `spec` into `dir`: over DDS through `o.train`, or in this process.
void train_run(const ReportOptions& o, const RunSpec& spec, const std::string& dir) {
  const std::string path =
      (fs::path(config::default_config_path()).parent_path() / spec.config).string();
  if (o.train && !spec.local) {
    o.train(spec, path, dir, o.steps);
    return;
  }
  config::RunConfig c = config::load_run_config(path, spec.sets);
  c.train.total_env_steps = o.steps;
  c.train.epsilon_decay_steps = std::min<std::uint64_t>(c.train.epsilon_decay_steps, o.steps / 2);
  train::TrainOptions t;
  t.run_dir = dir;
  t.quiet = true;
  t.evaluate = false;
  train::train_local(c, t);
}

// 1. The runs, each taken from --runs or trained into out/runs/NAME.
std::vector<Run> gather_runs(const ReportOptions& o, const std::vector<RunSpec>& specs,
                             const fs::path& out, const Progress& progress) {
  std::vector<Run> runs;
  for (std::size_t k = 0; k < specs.size(); ++k) {
    Run r;
    r.spec = specs[k];
    if (auto it = o.runs.find(r.spec.name); it != o.runs.end()) {
      r.dir = it->second;
      r.source = "taken from " + r.dir;
    } else {
      r.dir = (out / "runs" / r.spec.name).string();
      progress.say(fmt::format("[{}/{}] training {} ({}), {} env steps", k + 1, specs.size(),
                               r.spec.name, r.spec.label, o.steps));
      const auto t0 = Clock::now();
      train_run(o, r.spec, r.dir);
      r.train_s = std::chrono::duration<double>(Clock::now() - t0).count();
      r.source = fmt::format("trained here: {} env steps in {:.0f} s", o.steps, r.train_s);
    }
    r.updates = rl::read_checkpoint_meta((fs::path(r.dir) / "best.ckpt").string()).updates;
    runs.push_back(r);
  }
  return runs;
}

// 2. Fig. 4: the neuron-count study on the start-up (runs 1-3).
std::vector<eval::Evaluated> neuron_study(const std::vector<Run>& runs,
                                          const eval::Scenario& startup, const fs::path& out,
                                          std::vector<Claim>& claims) {
  std::vector<eval::Evaluated> neurons;
  for (int k : {1, 2, 3}) neurons.push_back(evaluate_policy(runs[k], startup, runs[k].spec.name));
  eval::plot_runs((out / "fig4-neurons.png").string(), startup, neurons,
                  {"Fig. 4: start-up with different numbers of neurons", 0.01});
  std::string m;
  bool only_default = true;
  for (std::size_t k = 0; k < neurons.size(); ++k) {
    const auto* e = event(neurons[k], "startup");
    const double off = e ? e->ss_mean_error_v : NAN;
    m += fmt::format("{}{}: {}", k ? "; " : "", runs[k + 1].spec.name,
                     e && e->window_complete && neurons[k].metrics.complete
                         ? fmt::format("settles {:+.3f} V from Vref", off)
                         : "the run stopped (" + neurons[k].run.message + ")");
    const bool tracks = e && e->window_complete && std::fabs(off) <= eval::kOffsetV;
    only_default = only_default && (k == 0 ? tracks : !tracks);
  }
  claims.push_back({"Fig. 4",
                    "M=8, N=P=16 settles 1 V from the nominal value; only M=4, N=P=8 "
                    "tracks it",
                    m, only_default,
                    fmt::format("M=4, N=P=8 settles within {:g} V of Vref and the other two do "
                                "not",
                                eval::kOffsetV)});
  return neurons;
}

// A start-up that completed: its overshoot, where it settles and when it is within 1 %.
std::string startup_summary(const eval::Evaluated& r, const eval::EventMetrics* e, double vref_v) {
  if (!e || !e->window_complete || !r.metrics.complete)
    return "the run stopped (" + r.run.message + ")";
  return fmt::format("overshoot {:.2f} V, settles at {:.2f} V, within 1 % after {}",
                     e->peak_deviation_v, vref_v + e->ss_mean_error_v, ms(e->rise_time_s));
}

// 3. Fig. 5: the reward-parameter study (the paper's choice, run 1, against run 4).
std::vector<eval::Evaluated> reward_study(const std::vector<Run>& runs,
                                          const eval::Evaluated& paper_startup,
                                          const eval::Scenario& startup, const fs::path& out,
                                          std::vector<Claim>& claims) {
  std::vector<eval::Evaluated> rewards{paper_startup,
                                       evaluate_policy(runs[4], startup, runs[4].spec.name)};
  eval::plot_runs((out / "fig5-rewards.png").string(), startup, rewards,
                  {"Fig. 5: start-up with different reward parameters", 0.01});
  const auto* e0 = event(rewards[0], "startup");
  const auto* e1 = event(rewards[1], "startup");
  const std::string m = fmt::format("alpha=1e-3, beta=1e-4: {}; alpha=1e-2, beta=1e-3: {}",
                                    startup_summary(rewards[1], e1, startup.vref_v),
                                    startup_summary(rewards[0], e0, startup.vref_v));
  e0 = rewards[0].metrics.complete ? e0 : nullptr;
  e1 = rewards[1].metrics.complete ? e1 : nullptr;
  const bool holds = e0 && e1 && e1->peak_deviation_v > 2.0 &&
                     std::fabs(e1->ss_mean_error_v) > 0.5 && e0->peak_deviation_v < 1.0 &&
                     e0->rise_time_s && *e0->rise_time_s <= 2e-3;
  claims.push_back({"Fig. 5",
                    "alpha=1e-3, beta=1e-4: 3.5 V overshoot, settles at 98.8 V; alpha=1e-2, "
                    "beta=1e-3: no obvious overshoot, at the reference within 2 ms",
                    m, holds,
                    "alpha=1e-3, beta=1e-4: overshoot above 2 V and settling more than 0.5 V "
                    "off; alpha=1e-2, beta=1e-3: overshoot below 1 V and within 1 % by 2 ms"});
  return rewards;
}

using StepRuns = std::vector<std::pair<std::string, std::vector<eval::Evaluated>>>;

// 4. Figs. 6-9: the CPL steps: the policy, the Table II PI, the strongest baseline and the
// paper-MDP policy on paper-500w and paper-900w.
StepRuns load_steps(const Run& main_run, const Run& paper_run, const fs::path& out,
                    const Progress& progress) {
  StepRuns steps;
  for (const char* name : {"paper-500w", "paper-900w"}) {
    progress.say(fmt::format("evaluating {} beside pi and {}", name, eval::kStrongestBaseline));
    const eval::Scenario s = eval::load_scenario(name);
    std::vector<eval::Evaluated> rs{
        evaluate_policy(main_run, s, "dqn"), eval::evaluate_baseline("pi", s, {}),
        eval::evaluate_baseline(eval::kStrongestBaseline, s, {}),
        evaluate_policy(paper_run, s, "dqn-paper-mdp"), eval::evaluate_baseline("toc", s, {})};
    eval::plot_runs(
        (out / fmt::format("{}.png", name)).string(), s, rs,
        {fmt::format("{}: the buckrl policy (dqn), the Table II PI, {}, the paper MDP, toc",
                     s.description, eval::kStrongestBaseline),
         0.01});
    steps.push_back({name, rs});
  }
  return steps;
}

// Figs. 6-7: deviation after the start-up on paper-500w.
void claim_500w(const std::vector<eval::Evaluated>& rs, std::vector<Claim>& claims) {
  const double vref_v = 100.0;
  auto after = [&](const eval::Evaluated& r) {
    return r.metrics.complete ? fmt::format("{:.3f} V", max_deviation_after(r, 0.08, vref_v))
                              : "stopped (" + r.run.message + ")";
  };
  const double dev = max_deviation_after(rs[0], 0.08, vref_v);
  claims.push_back(
      {"Figs. 6-7", "300 -> 500 -> 300 W: voltage deviation below 0.2 % (0.2 V) all the time",
       fmt::format("after the start-up (t >= 0.08 s) the policy stays within {:.3f} V ({:.2f} "
                   "%); the Table II PI within {}, {} within {}, the paper's MDP within {}",
                   dev, 100.0 * dev / vref_v, after(rs[1]), eval::kStrongestBaseline, after(rs[2]),
                   after(rs[3])),
       rs[0].metrics.complete && 100.0 * dev / vref_v < 0.2,
       fmt::format("the policy within 0.2 V after 0.08 s; the time-optimal bound of these "
                   "steps is {:.3f} V",
                   event(rs[0], "load") ? event(rs[0], "load")->bound_v.value_or(NAN) : NAN)});
}

// Figs. 8-9: the 900 W step's peak and settling against the PI's.
void claims_900w(const std::vector<eval::Evaluated>& r9, std::vector<Claim>& claims) {
  const auto *d = event(r9[0], "load"), *p = event(r9[1], "load"), *t = event(r9[2], "load"),
             *q = event(r9[3], "load");
  if (!d || !p || !t) return;
  const std::string stopped = "stopped before the step (" + r9[3].run.message + ")";
  claims.push_back(
      {"Figs. 8-9", "300 -> 900 W: the PI overshoots 4.5 V, the DRL controller 0.5 V",
       fmt::format("the Table II PI {:.2f} V, the policy {:.2f} V, {} {:.2f} V, the paper's "
                   "MDP {}; the time-optimal bound {:.2f} V",
                   p->peak_deviation_v, d->peak_deviation_v, eval::kStrongestBaseline,
                   t->peak_deviation_v, q ? fmt::format("{:.2f} V", q->peak_deviation_v) : stopped,
                   d->bound_v.value_or(NAN)),
       d->peak_deviation_v <= 0.5 * p->peak_deviation_v,
       fmt::format("the policy's peak at most half the PI's (the paper's ratio is 1/9); its "
                   "0.5 V {} the time-optimal bound {:.2f} V within the 20 A limit",
                   0.5 < d->bound_v.value_or(0.0) ? "is below" : "is above",
                   d->bound_v.value_or(NAN))});
  const bool faster = d->settling_1pct_s &&
                      (!p->settling_1pct_s || *d->settling_1pct_s <= 0.5 * *p->settling_1pct_s);
  claims.push_back(
      {"Figs. 8-9",
       "300 -> 900 W: the PI settles in about 10 ms, the DRL controller in 5 ms or less",
       fmt::format("into +-1 %: the Table II PI {}, the policy {}, {} {}, the paper's MDP {}",
                   ms(p->settling_1pct_s), ms(d->settling_1pct_s), eval::kStrongestBaseline,
                   ms(t->settling_1pct_s), q ? ms(q->settling_1pct_s) : stopped),
       faster && *d->settling_1pct_s <= 5e-3,
       "the policy within +-1 % by 5 ms and in at most half the PI's time"});
}

// What the page shows, gathered by the steps here.
struct Page {
  std::vector<Run> runs;
  std::vector<Claim> claims;
  std::vector<eval::Evaluated> neurons, rewards;
  StepRuns steps, mcu;
  std::string curves;
  HeatMap lc, vp;          // against eval::kStrongestBaseline
  HeatMap lc_toc, vp_toc;  // against toc, the near-time-optimal baseline
};

// 6. Robustness heat maps against eval::kStrongestBaseline and toc: (L, C) and (Vin, CPL step
// power), into robust-lc.png, robust-vin-p.png and the same names with -toc.
void robustness_maps(Page& p, const fs::path& out, int grid, const Progress& progress) {
  const config::RunConfig dc = config::load_run_config(config::default_config_path());
  const sim::PlantRanges& r = dc.randomize;
  auto against = [](const std::string& file) {
    return std::vector<std::pair<std::string, std::string>>{{eval::kStrongestBaseline, file},
                                                            {"toc", file + "-toc"}};
  };
  const std::vector<HeatMap> lc = heat_maps(
      p.runs[0], against("robust-lc"), out,
      {grid, r.inductance_h.lo, r.inductance_h.hi, r.capacitance_f.lo, r.capacitance_f.hi, "L [mH]",
       "C [uF]", 1e3, 1e6},
      [](const eval::Scenario& s, double l, double c) {
        sim::PlantParams q = s.plant;
        q.inductance_h = l;
        q.capacitance_f = c;
        return eval::with_plant(s, q);
      },
      progress);
  const std::vector<HeatMap> vp = heat_maps(
      p.runs[0], against("robust-vin-p"), out,
      {grid, r.vin_v.lo, r.vin_v.hi, r.p_cpl_w.lo, r.p_cpl_w.hi, "Vin [V]", "CPL step power [W]",
       1.0, 1.0},
      [](const eval::Scenario& s, double vin, double p_w) {
        sim::PlantParams q = s.plant;
        q.vin_v = vin;
        eval::Scenario sc = eval::with_plant(s, q);
        sc.load_w = sim::StepSchedule({{0.0, 300.0}, {0.08, p_w}, {0.14, 300.0}});
        return sc;
      },
      progress);
  p.lc = lc[0];
  p.lc_toc = lc[1];
  p.vp = vp[0];
  p.vp_toc = vp[1];
}

const Run& run_named(const std::vector<Run>& runs, const std::string& name) {
  for (const auto& r : runs)
    if (r.spec.name == name) return r;
  throw std::logic_error("report: no run " + name);
}

// 7. Sim to real: the policy trained on the ideal plant and pi-tuned beside the policy
// trained with the MCU effects, pi-tuned-mcu and smc, on the three MCU scenarios.
StepRuns sim_to_real(const Run& ideal_run, const Run& mcu_run, const fs::path& out,
                     const Progress& progress) {
  StepRuns steps;
  for (const char* name : {"mcu-startup", "mcu-500w", "mcu-900w"}) {
    progress.say(fmt::format("evaluating {}: the policies on the MCU setup", name));
    const eval::Scenario s = eval::load_scenario(name);
    steps.push_back(
        {name,
         {evaluate_policy(ideal_run, s, "dqn"), eval::evaluate_baseline("pi-tuned", s, {}),
          evaluate_policy(mcu_run, s, "dqn-mcu"), eval::evaluate_baseline("pi-tuned-mcu", s, {}),
          eval::evaluate_baseline("smc", s, {})}});
  }
  const eval::Scenario s = eval::load_scenario("mcu-900w");
  eval::plot_runs((out / "mcu-900w.png").string(), s, steps.back().second,
                  {"mcu-900w: trained on the ideal plant (dqn, pi-tuned) and on the MCU setup "
                   "(dqn-mcu, pi-tuned-mcu), smc",
                   0.01});
  return steps;
}

// One row per controller of `steps`: its metrics won, tied and lost against pi-tuned-mcu over
// every MCU scenario, and its faults.
std::string sim_to_real_table(const StepRuns& steps) {
  static const char* kTrainedOn[] = {"ideal plant", "ideal plant", "MCU setup, randomized",
                                     "MCU setup", "(model-based)"};
  std::string h =
      "<table><tr><th>controller</th><th>trained or tuned on</th><th>against pi-tuned-mcu: "
      "better / tied / worse metrics</th><th>faults (LC limit cycle, OFF offset, I current)"
      "</th></tr>\n";
  const std::size_t reference = 3;  // pi-tuned-mcu
  for (std::size_t c = 0; c < steps.front().second.size(); ++c) {
    int wins = 0, ties = 0, losses = 0;
    std::string fault;
    for (const auto& [name, rs] : steps) {
      const eval::Comparison k = eval::compare_metrics(rs[c].metrics, rs[reference].metrics);
      wins += k.wins;
      ties += k.ties;
      losses += k.losses;
      fault += fmt::format("{}{}: {}", fault.empty() ? "" : ", ", name, faults(rs[c].metrics));
    }
    h += fmt::format("<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>\n",
                     esc(steps.front().second[c].run.controller), kTrainedOn[c],
                     c == reference ? "-" : fmt::format("{} / {} / {}", wins, ties, losses),
                     esc(fault));
  }
  return h + "</table>\n";
}

// The page's head: title, the claims and the runs.
void write_head(std::ostringstream& body, const Page& p, const ReportSummary& summary) {
  body << page_start();
  body << "<h1>A DQN voltage controller for a buck converter with CPLs: the paper's evaluation, "
          "reproduced by buckrl</h1>\n";
  body << fmt::format(
      "<p class='note'>Cui, Yan and Zhang's figures, each beside what buckrl measures on the "
      "switched model (CVODE) and, for every load step, the time-optimal bound: the least peak "
      "deviation any controller can reach within the inductor current limit. {} of {} of the "
      "paper's claims are reproduced. Regenerate with <code>buckrl report --out DIR</code> "
      "(<code>--runs NAME=DIR</code> takes existing run folders).</p>\n",
      summary.claims_held, summary.claims);
  body << "<h2>The paper's claims</h2>\n" << claims_table(p.claims);
  body << "<h2>Runs</h2>\n<table><tr><th>run</th><th>what differs</th><th>updates</th>"
          "<th>source</th></tr>\n";
  for (const auto& r : p.runs)
    body << fmt::format("<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>\n", esc(r.spec.name),
                        esc(r.spec.label), r.updates, esc(r.source));
  body << "</table>\n<p class='note'>The paper's MDP (deploy/configs/paper.toml) is the paper as "
          "printed: the eq. 11 state, its 18 carrier-tuning actions on a fixed level, the eq. 12 "
          "reward. buckrl's (deploy/configs/default.toml) adds iL to the state and lets the policy "
          "supervise the double-loop law of pi-tuned: the law holds at start-up and inside a band "
          "around Vref (law_band_v), "
          "the policy chooses full on or full off within the 20 A limit after load steps. The "
          "studies of Figs. 4-5 vary the paper's MDP, as the paper did. Each run's best.ckpt is "
          "the one chosen on the validation scenarios.</p>\n";
}

// Each figure: the paper's claim beside buckrl's measurement, the plot (the time-optimal
// bound marked in every load step's zoom), and the metrics with their bounds.
void write_figures(std::ostringstream& body, const Page& p) {
  auto claims_of = [&](const std::string& figure) {
    std::vector<Claim> of;
    for (const auto& c : p.claims)
      if (c.figure == figure) of.push_back(c);
    return claims_table(of);
  };
  body << "<h2>Fig. 4: the number of neurons (the paper's MDP)</h2>\n"
       << claims_of("Fig. 4") << "<img src='fig4-neurons.png'>\n"
       << metrics_table(p.neurons);
  body << "<h2>Fig. 5: the reward parameters (the paper's MDP)</h2>\n"
       << claims_of("Fig. 5") << "<img src='fig5-rewards.png'>\n"
       << metrics_table(p.rewards);
  int fig = 6;
  for (const auto& [name, rs] : p.steps) {
    const std::string figure = fmt::format("Figs. {}-{}", fig, fig + 1);
    body << fmt::format("<h2>{}: {}</h2>\n", figure, name) << claims_of(figure)
         << fmt::format("<img src='{}.png'>\n", name) << metrics_table(rs);
    fig += 2;
  }
  body << "<h2>Training</h2>\n<img src='" << p.curves << "'>\n";
  body << fmt::format(
      "<h2>Robustness over the plant space</h2>\n<p>The default policy against {} and against "
      "toc (the strongest classical controllers buckrl has, the same 20 A current limit; toc "
      "keeps its nominal model) on paper-900w, each plant coloured by the verdict over every "
      "metric of the three events.</p>\n",
      eval::kStrongestBaseline);
  for (const auto& [name, lc, vp] : {std::tuple{eval::kStrongestBaseline, &p.lc, &p.vp},
                                     std::tuple{"toc", &p.lc_toc, &p.vp_toc}})
    body << fmt::format(
        "<h3>Against {}: L and C (Vin 200 V)</h3><img src='{}'><p class='note'>{}</p>\n"
        "<h3>Against {}: Vin and the CPL step (300 W -> P -> 300 W)</h3><img src='{}'>"
        "<p class='note'>{}</p>\n",
        name, lc->png, esc(lc->caption), name, vp->png, esc(vp->caption));
  body << "<h2>Sim to real: on a typical MCU setup</h2>\n<p>Every figure above is on the "
          "ideal sampled controller. The MCU scenarios (deploy/scenarios/mcu-*.toml, each figure "
          "sourced in the file) add one period of computation delay, 12-bit ADCs with noise and "
          "gain error, a 5000-count DPWM, dead time, Ron, ESR and DCR. The policy and PI of the "
          "ideal plant (dqn, pi-tuned) beside the policy trained with the effects randomized "
          "(dqn-mcu, deploy/configs/mcu.toml) and the PI retuned on them (pi-tuned-mcu).</p>\n"
       << sim_to_real_table(p.mcu) << "<img src='mcu-900w.png'>\n";
  for (const auto& [name, rs] : p.mcu) body << "<h3>" << name << "</h3>\n" << metrics_table(rs);
}

// 7. The page: report.html beside its PNG files.
ReportSummary write_page(const Page& p, const fs::path& out, const Progress& progress) {
  ReportSummary summary;
  for (const auto& c : p.claims) summary.claims_held += c.holds;
  summary.claims = static_cast<int>(p.claims.size());
  std::ostringstream body;
  write_head(body, p, summary);
  write_figures(body, p);
  summary.wall_s = progress.elapsed();
  body << fmt::format("<p class='note'>Written in {:.0f} s.</p>\n</body></html>\n", summary.wall_s);
  summary.html = (out / "report.html").string();
  std::ofstream(summary.html) << body.str();
  if (!fs::exists(summary.html)) throw std::runtime_error("report: cannot write " + summary.html);
  summary.images = {"fig4-neurons.png", "fig5-rewards.png", "paper-500w.png", "paper-900w.png",
                    p.curves,           p.lc.png,           p.vp.png,         p.lc_toc.png,
                    p.vp_toc.png,       "mcu-900w.png"};
  return summary;
}

}  // namespace

ReportSummary write_report(const ReportOptions& o) {
  const std::vector<RunSpec> specs = report_runs();
  check_options(o, specs);
  const fs::path out(o.out_dir);
  fs::create_directories(out);
  const Progress progress(o.quiet);
  Page p;
  p.runs = gather_runs(o, specs, out, progress);
  progress.say("evaluating the neuron-count and reward studies on paper-startup");
  const eval::Scenario startup = eval::load_scenario("paper-startup");
  p.neurons = neuron_study(p.runs, startup, out, p.claims);
  p.rewards = reward_study(p.runs, p.neurons[0], startup, out, p.claims);
  p.steps = load_steps(p.runs[0], p.runs[1], out, progress);
  claim_500w(p.steps[0].second, p.claims);
  claims_900w(p.steps[1].second, p.claims);
  progress.say("plotting the training curves");
  p.curves = curves_plot(p.runs, out);
  robustness_maps(p, out, o.grid, progress);
  p.mcu = sim_to_real(p.runs[0], run_named(p.runs, "mcu"), out, progress);
  const ReportSummary summary = write_page(p, out, progress);
  progress.say(fmt::format("wrote {} ({} of {} claims reproduced)", summary.html,
                           summary.claims_held, summary.claims));
  return summary;
}

}  // namespace buckrl::report
