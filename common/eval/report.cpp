#include "eval/report.hpp"

#include <fmt/format.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <stdexcept>

#include "control/pi.hpp"

namespace buckrl::eval {

namespace fs = std::filesystem;

namespace {
std::string opt_ms(const std::optional<double>& v) {
  return v ? fmt::format("{:.2f}", *v * 1e3) : std::string("-");
}
std::string opt_v(const std::optional<double>& v, const char* f = "{:.2f}") {
  return v ? fmt::format(fmt::runtime(f), *v) : std::string("-");
}
nlohmann::json opt_json(const std::optional<double>& v) {
  return v ? nlohmann::json(*v) : nlohmann::json(nullptr);
}
}  // namespace

Evaluated evaluate(const Scenario& s, control::Controller& controller,
                   const sim::SimulatorOptions& options) {
  Evaluated e;
  e.run = run_scenario(s, controller, options);
  e.metrics = compute_metrics(s, e.run);
  return e;
}

Evaluated evaluate_pi(const Scenario& s, const sim::SimulatorOptions& options) {
  control::DoubleLoopPi pi(s.pi);
  return evaluate(s, pi, options);
}

nlohmann::json to_json(const Comparison& c) {
  nlohmann::json worse = nlohmann::json::array();
  for (const auto& m : c.metrics)
    if (m.outcome < 0) worse.push_back(m.event + " " + m.metric);
  return {{"better", c.wins},
          {"tied", c.ties},
          {"worse", c.losses},
          {"complete", c.complete},
          {"beats_on_every_metric", c.beats_on_every_metric()},
          {"current_violations", c.current_violations()},
          {"worse_metrics", worse}};
}

std::string format_table(const Scenario& s, const std::vector<Evaluated>& results) {
  std::string out =
      fmt::format("scenario {} ({}), Vref {:g} V, {:g} s\n", s.name, s.file, s.vref_v, s.t_end_s);
  out += fmt::format("{:<12} {:<22} {:>9} {:>7} {:>8} {:>8} {:>9} {:>9} {:>8} {:>9} {:>7} {:>9}\n",
                     "controller", "event", "peak[V]", "peak%", "ts1%[ms]", "ts.2%[ms]",
                     "ss_err[V]", "ripple[V]", "IAE[mVs]", "bound", "ratio", "iL_pk[A]");
  for (const auto& r : results) {
    for (const auto& e : r.metrics.events) {
      if (!e.reached) {
        out += fmt::format("{:<12} {:<22} not reached: the run stopped before this event\n",
                           r.run.controller, event_label(e));
        continue;
      }
      // Load events: least peak deviation (V). Startup: least rise time (ms).
      const std::string bound =
          e.rise_bound_s ? opt_ms(e.rise_bound_s) + "ms" : opt_v(e.bound_v, "{:.3f}V");
      const auto ss = [&](double v) {
        return e.window_complete ? fmt::format("{:.3f}", v) : std::string("-");
      };
      // "!" marks a peak beyond the current rating plus one period's rise.
      out += fmt::format(
          "{:<12} {:<22} {:>9.3f} {:>7.2f} {:>8} {:>8} {:>9} {:>9} {:>8.2f} {:>9} {:>7} "
          "{:>8.2f}{}\n",
          r.run.controller, event_label(e), e.peak_deviation_v, e.peak_deviation_pct,
          opt_ms(e.settling_1pct_s), opt_ms(e.settling_0p2pct_s), ss(e.ss_mean_error_v),
          ss(e.ss_ripple_pp_v), e.iae_v_s * 1e3, bound, opt_v(e.bound_ratio, "{:.1f}"), e.peak_il_a,
          e.current_violation ? "!" : " ");
    }
    if (r.run.status != RunStatus::kOk)
      out += fmt::format("{:<12} status {}: {}\n", r.run.controller, to_string(r.run.status),
                         r.run.message);
  }
  return out;
}

nlohmann::json to_json(const Scenario& s, const std::vector<Evaluated>& results) {
  nlohmann::json j;
  j["scenario"] = {{"name", s.name},
                   {"file", s.file},
                   {"t_end_s", s.t_end_s},
                   {"vref_v", s.vref_v},
                   {"plant",
                    {{"vin_v", s.plant.vin_v},
                     {"inductance_h", s.plant.inductance_h},
                     {"capacitance_f", s.plant.capacitance_f},
                     {"load_resistance_ohm", std::isfinite(s.plant.load_resistance_ohm)
                                                 ? nlohmann::json(s.plant.load_resistance_ohm)
                                                 : nlohmann::json(nullptr)},
                     {"inductor_resistance_ohm", s.plant.inductor_resistance_ohm},
                     {"cpl_vmin_v", s.plant.cpl_vmin_v},
                     {"switching_frequency_hz", s.plant.switching_frequency_hz},
                     {"topology", util::name_of(sim::kTopologyNames, s.plant.topology)}}},
                   {"current_max_a", s.current_max_a}};
  j["results"] = nlohmann::json::array();
  for (const auto& r : results) {
    nlohmann::json ev = nlohmann::json::array();
    for (const auto& e : r.metrics.events) {
      if (!e.reached) {
        ev.push_back({{"kind", e.kind},
                      {"t_s", e.t_s},
                      {"before", e.before},
                      {"after", e.after},
                      {"reached", false}});
        continue;
      }
      ev.push_back({{"kind", e.kind},
                    {"reached", true},
                    {"t_s", e.t_s},
                    {"t_end_s", e.t_end_s},
                    {"before", e.before},
                    {"after", e.after},
                    {"peak_deviation_v", e.peak_deviation_v},
                    {"peak_deviation_pct", e.peak_deviation_pct},
                    {"rise_time_s", opt_json(e.rise_time_s)},
                    {"rise_bound_s", opt_json(e.rise_bound_s)},
                    {"settling_1pct_s", opt_json(e.settling_1pct_s)},
                    {"settling_0p2pct_s", opt_json(e.settling_0p2pct_s)},
                    {"window_complete", e.window_complete},
                    {"ss_mean_error_v", e.window_complete ? nlohmann::json(e.ss_mean_error_v)
                                                          : nlohmann::json(nullptr)},
                    {"ss_ripple_pp_v", e.window_complete ? nlohmann::json(e.ss_ripple_pp_v)
                                                         : nlohmann::json(nullptr)},
                    {"iae_v_s", e.iae_v_s},
                    {"bound_v", opt_json(e.bound_v)},
                    {"bound_sampled_v", opt_json(e.bound_sampled_v)},
                    {"bound_ratio", opt_json(e.bound_ratio)},
                    {"peak_il_a", e.peak_il_a},
                    {"il_allowed_a", e.il_allowed_a},
                    {"current_violation", e.current_violation},
                    {"ripple_floor_v", e.ripple_floor_v},
                    {"sensor_error_floor_v", e.sensor_error_floor_v},
                    {"noise_ripple_floor_v", e.noise_ripple_floor_v},
                    {"fine_band_unresolved", e.fine_band_unresolved},
                    {"limit_cycle", e.limit_cycle},
                    {"offset", e.offset},
                    {"peak_resolution_v", e.peak_resolution_v}});
    }
    nlohmann::json row = {{"controller", r.run.controller}, {"status", to_string(r.run.status)},
                          {"message", r.run.message},       {"complete", r.metrics.complete},
                          {"wall_s", r.run.wall_s},         {"events", ev}};
    nlohmann::json versus = nlohmann::json::object();
    for (const char* b : kVerdictBaselines)
      if (const Evaluated* base = find_result(results, b); base && base != &r)
        versus[b] = to_json(compare(r, *base));
    if (versus.contains("pi")) row["versus_pi"] = versus["pi"];
    row["versus"] = versus;
    row["noise_seeds"] = r.seed_metrics.size() + 1;  // the verdicts' paired noise streams
    j["results"].push_back(row);
  }
  return j;
}

std::string baseline_label(const std::string& name) { return name == "pi" ? "PI" : name; }

const Evaluated* find_result(const std::vector<Evaluated>& results, const std::string& name) {
  for (const auto& r : results)
    if (r.run.controller == name) return &r;
  return nullptr;
}

const Evaluated* find_pi(const std::vector<Evaluated>& results) {
  return find_result(results, "pi");
}

Scenario with_noise_seed(const Scenario& s, int k) {
  Scenario out = s;
  out.platform.seed += static_cast<std::uint64_t>(k);
  return out;
}

Comparison compare(const Evaluated& candidate, const Evaluated& baseline) {
  if (candidate.seed_metrics.empty() ||
      candidate.seed_metrics.size() != baseline.seed_metrics.size())
    return compare_metrics(candidate.metrics, baseline.metrics);
  std::vector<Metrics> a{candidate.metrics}, b{baseline.metrics};
  a.insert(a.end(), candidate.seed_metrics.begin(), candidate.seed_metrics.end());
  b.insert(b.end(), baseline.seed_metrics.begin(), baseline.seed_metrics.end());
  return compare_over_seeds(a, b);
}

std::string format_verdicts(const std::vector<Evaluated>& results) {
  auto is_verdict_baseline = [](const std::string& n) {
    for (const char* b : kVerdictBaselines)
      if (n == b) return true;
    return false;
  };
  std::string out;
  for (const char* b : kVerdictBaselines) {
    const Evaluated* base = find_result(results, b);
    if (!base) continue;
    for (const auto& r : results)
      if (&r != base && !is_verdict_baseline(r.run.controller))
        out +=
            fmt::format("{}: {}\n", r.run.controller, compare(r, *base).summary(baseline_label(b)));
  }
  // The strongest baseline against the paper's.
  const Evaluated* pi = find_pi(results);
  const Evaluated* strongest = find_result(results, kStrongestBaseline);
  if (pi && strongest)
    out += fmt::format("{}: {}\n", kStrongestBaseline, compare(*strongest, *pi).summary("PI"));
  // The ablation: a policy against its own law held alone.
  for (const auto& r : results)
    for (const auto& h : results)
      if (r.run.controller.starts_with("dqn") && h.run.controller.starts_with("hold:"))
        out += fmt::format("{} against {}: {}\n", r.run.controller, h.run.controller,
                           compare(r, h).summary(h.run.controller));
  return out;
}

void write_trace_csv(const std::string& path, const RunResult& run) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (!f) throw std::runtime_error(fmt::format("cannot write {}", path));
  std::fputs("t_s,vo_v,il_a,duty,p_cpl_w,vin_v,d1_a_per_s,d2_v_per_s\n", f);
  for (const auto& p : run.trace)
    fmt::print(f, "{:.9g},{:.9g},{:.9g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g}\n", p.t_s, p.vo_v,
               p.il_a, p.duty, p.p_cpl_w, p.vin_v, p.d1_a_per_s, p.d2_v_per_s);
  const bool failed = std::ferror(f) != 0;
  if (std::fclose(f) != 0 || failed)
    throw std::runtime_error(fmt::format("error writing {}", path));
}

void plot_runs(const std::string& path, const Scenario& s, const std::vector<Evaluated>& results,
               const PlotOptions& options) {
  const bool svg = path.ends_with(".svg");
  if (!svg && !path.ends_with(".png"))
    throw std::runtime_error(fmt::format("plot {}: the name must end in .png or .svg", path));
  const fs::path dir =
      fs::temp_directory_path() / fmt::format("buckrl-plot-{}-{}", ::getpid(), std::rand());
  fs::create_directories(dir);
  std::vector<std::string> csv;
  for (size_t i = 0; i < results.size(); ++i) {
    csv.push_back((dir / fmt::format("run{}.csv", i)).string());
    write_trace_csv(csv.back(), results[i].run);
  }
  std::vector<double> load_events;
  for (size_t i = 1; i < s.load_w.steps().size(); ++i)
    load_events.push_back(s.load_w.steps()[i].t_s);
  const int zooms = static_cast<int>(load_events.size());
  const int rows = zooms > 0 ? 3 : 2;

  std::string gp;
  gp += svg ? "set terminal svg size 1400,1000 dynamic font 'Sans,12' background '#ffffff'\n"
            : "set terminal pngcairo size 1400,1000 font 'Sans,11'\n";
  gp += fmt::format("set output '{}'\n", path);
  gp += "set datafile separator ','\nset grid lc rgb '#dddddd'\nset key top right\n";
  gp += "set style line 1 lw 2 lc rgb '#1f77b4'\nset style line 2 lw 2 lc rgb '#d62728'\n";
  gp += "set style line 3 lw 2 lc rgb '#2ca02c'\nset style line 4 lw 2 lc rgb '#9467bd'\n";
  gp += fmt::format("set multiplot title '{}'\n",
                    options.title.empty() ? s.name + ": " + s.description : options.title);
  auto plot_cmd = [&](const char* column, const char* extra) {
    std::string c = "plot ";
    for (size_t i = 0; i < csv.size(); ++i)
      c += fmt::format("{}'{}' using 1:{} with lines ls {} title '{}'", i ? ", " : "", csv[i],
                       column, i % 4 + 1, results[i].run.controller);
    return c + extra + "\n";
  };
  const double h = 0.96 / rows;  // the top 4 % holds the multiplot title
  // Row 1: vo over the whole run with the +-1 % band.
  gp += fmt::format("set size 1,{0}\nset origin 0,{1}\n", h, 0.96 - h);
  gp += "set ylabel 'v_o [V]'\nset xlabel 't [s]'\n";
  gp += fmt::format("set xrange [0:{}]\nset yrange [*:*]\n", s.t_end_s);
  gp += plot_cmd("2", fmt::format(", {0} with lines dt 2 lc rgb '#888888' title '±1 %', {1} with "
                                  "lines dt 2 lc rgb '#888888' notitle",
                                  s.vref_v * 1.01, s.vref_v * 0.99)
                          .c_str());
  // Row 2: one zoom per load event, with the time-optimal bound as dashed limits.
  for (int z = 0; z < zooms; ++z) {
    const double t0 = load_events[z];
    const double before = s.load_w.value_at(t0 - 1e-12), after = s.load_w.value_at(t0);
    const double di = (after - before) / s.vref_v;
    const double bound = time_optimal_deviation_v(di, s.plant.inductance_h, s.plant.capacitance_f,
                                                  s.vin_v.value_at(t0), s.vref_v);
    const double bound_v = di > 0 ? s.vref_v - bound : s.vref_v + bound;
    gp += fmt::format("set size {0},{1}\nset origin {2},{3}\n", 1.0 / zooms, h, z * 1.0 / zooms,
                      h * (rows - 2));
    gp += fmt::format("set xrange [{}:{}]\nset yrange [*:*]\n",
                      t0 - 0.2 * options.zoom_half_width_s, t0 + options.zoom_half_width_s);
    gp += fmt::format("set title '{:g} -> {:g} W at {:g} s'\n", before, after, t0);
    gp += plot_cmd(
        "2", fmt::format(
                 ", {} with lines dt 3 lw 2 lc rgb '#ff7f0e' title 'time-optimal bound {:.2f} V'",
                 bound_v, bound)
                 .c_str());
    gp += "unset title\n";
  }
  // Last row: inductor current.
  gp += fmt::format("set size 1,{}\nset origin 0,0\n", h);
  gp += fmt::format("set xrange [0:{}]\nset yrange [*:*]\nset ylabel 'i_L [A]'\n", s.t_end_s);
  gp += plot_cmd("3", "");
  gp += "unset multiplot\n";

  std::error_code ec;
  try {
    run_gnuplot((dir / "plot.gp").string(), gp, path);
  } catch (...) {
    fs::remove_all(dir, ec);
    throw;
  }
  fs::remove_all(dir, ec);
}

void run_gnuplot(const std::string& script, const std::string& commands, const std::string& what) {
  {
    std::ofstream f(script);
    f << commands;
    if (!f) throw std::runtime_error(fmt::format("cannot write {}", script));
  }
  const std::string err_path = script + ".err";
  const int rc = std::system(fmt::format("gnuplot '{}' 2>'{}'", script, err_path).c_str());
  std::string err;
  {
    std::ifstream e(err_path);
    err.assign(std::istreambuf_iterator<char>(e), {});
  }
  std::error_code ec;
  fs::remove(script, ec);
  fs::remove(err_path, ec);
  if (rc != 0)
    throw std::runtime_error(
        fmt::format("gnuplot failed for {} (install gnuplot-nox): {}", what, err));
}

}  // namespace buckrl::eval
