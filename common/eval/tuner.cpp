#include "eval/tuner.hpp"

#include <fmt/format.h>
#include <nlopt.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "eval/metrics.hpp"
#include "eval/report.hpp"

namespace buckrl::eval {

PiCost pi_cost(const control::PiConfig& pi, const std::vector<Scenario>& cases,
               const sim::SimulatorOptions& options, double startup_overshoot_max_v) {
  PiCost c;
  auto infeasible = [&](const std::string& why) {
    c.penalty += kInfeasiblePenalty;
    if (c.why.empty()) c.why = why;
  };
  for (std::size_t k = 0; k < cases.size(); ++k) {
    const Scenario& s = cases[k];
    control::PiConfig p = pi;
    p.vref_v = s.vref_v;
    p.sample_period_s = s.plant.period_s();
    control::DoubleLoopPi ctrl(p);
    const Evaluated e = evaluate(s, ctrl, options);
    const std::string where = fmt::format("case {} ({})", k, s.name);
    if (e.run.status != RunStatus::kOk) infeasible(where + ": " + e.run.message);
    for (const EventMetrics& m : e.metrics.events) {
      if (!m.reached) continue;
      const double window_ms = (m.t_end_s - m.t_s) * 1e3;
      c.cost += m.iae_v_s * 1e3 + (m.settling_0p2pct_s ? *m.settling_0p2pct_s * 1e3 : window_ms) +
                m.peak_deviation_v;
      if (m.limit_cycle)
        infeasible(fmt::format("{} {}: limit cycle ({:.3f} V ripple)", where, event_label(m),
                               m.ss_ripple_pp_v));
      if (m.offset)
        infeasible(
            fmt::format("{} {}: offset ({:.3f} V)", where, event_label(m), m.ss_mean_error_v));
      if (m.current_violation)
        infeasible(fmt::format("{} {}: current {:.1f} A above the {:.1f} A allowed", where,
                               event_label(m), m.peak_il_a, m.il_allowed_a));
      if (m.kind == "startup" && m.peak_deviation_v > startup_overshoot_max_v)
        infeasible(fmt::format("{} {}: overshoot {:.3f} V above the {:g} V allowed", where,
                               event_label(m), m.peak_deviation_v, startup_overshoot_max_v));
    }
  }
  c.cost += c.penalty;
  return c;
}

TuningCases tuning_cases(std::vector<Scenario> paper, const sim::PlantParams& nominal,
                         const sim::PlantRanges& space, double vref_v, int plants,
                         std::uint64_t seed) {
  if (paper.empty()) throw std::invalid_argument("tuning_cases: no paper scenarios");
  if (plants < 0) throw std::invalid_argument("tuning_cases: plants must be >= 0");
  TuningCases r;
  r.cases = std::move(paper);
  const Scenario step = r.cases.back();
  // Each axis's ends (low L, high Vin, low C first); a fixed range has one.
  auto ends = [](const sim::Range& r, bool high_first) {
    if (r.fixed()) return std::vector<double>{r.lo};
    return high_first ? std::vector<double>{r.hi, r.lo} : std::vector<double>{r.lo, r.hi};
  };
  for (double l : ends(space.inductance_h, false))
    for (double vin : ends(space.vin_v, true))
      for (double cap : ends(space.capacitance_f, false)) {
        sim::PlantParams p = nominal;
        p.inductance_h = l;
        p.vin_v = vin;
        p.capacitance_f = cap;
        Scenario s = with_plant(step, p);
        s.name = fmt::format("{} corner L {:g} mH Vin {:g} V C {:g} uF", step.name, l * 1e3, vin,
                             cap * 1e6);
        r.cases.push_back(std::move(s));
        ++r.corners;
      }
  sim::PlantSampler sampler(nominal, space, vref_v, seed);
  for (int k = 0; k < plants; ++k) {
    Scenario s = with_plant(step, sampler.sample().plant);
    s.name = fmt::format("{} plant {}", step.name, k);
    r.cases.push_back(std::move(s));
  }
  return r;
}

Status validate(const TuneOptions& o) {
  if (o.grid < 1 || o.grid > 9)
    return Status::error(fmt::format("grid must be in [1, 9] (got {})", o.grid));
  if (o.budget < 1) return Status::error(fmt::format("budget must be >= 1 (got {})", o.budget));
  if (!(o.startup_overshoot_max_v > 0.0))
    return Status::error(
        fmt::format("max overshoot must be > 0 V (got {})", o.startup_overshoot_max_v));
  if (o.search == TuneSearch::kGlobal) {
    if (!(o.global_share > 0.0 && o.global_share < 1.0))
      return Status::error(fmt::format("global_share must be in (0, 1) (got {})", o.global_share));
    if (o.budget < 100)
      return Status::error(fmt::format(
          "budget {} is too small for the global search (at least 100; or --search grid)",
          o.budget));
    return {};
  }
  const int grid_points = o.grid * o.grid * o.grid * o.grid;
  if (o.budget < grid_points)
    return Status::error(
        fmt::format("budget {} is below the grid's {} points (grid^4)", o.budget, grid_points));
  if (!(o.spread > 1.0) || !std::isfinite(o.spread)) return Status::error("spread must be > 1");
  return {};
}

namespace {

constexpr int kDims = 4;

control::PiConfig with_gains(control::PiConfig p, const double* log_gains) {
  p.kvp = std::exp(log_gains[0]);
  p.kvi = std::exp(log_gains[1]);
  p.kcp = std::exp(log_gains[2]);
  p.kci = std::exp(log_gains[3]);
  return p;
}

struct Search {
  const std::vector<Scenario>* cases;
  const TuneOptions* options;
  control::PiConfig base;
  TuneResult result;
  std::string phase;
  double best_any = std::numeric_limits<double>::infinity();
  std::array<double, kDims> best_any_x{};

  double evaluate(const double* x) { return evaluate_cost(x).cost; }

  PiCost evaluate_cost(const double* x) {
    const control::PiConfig p = with_gains(base, x);
    const PiCost c = pi_cost(p, *cases, options->sim, options->startup_overshoot_max_v);
    ++result.evaluations;
    if (c.cost < best_any) {
      best_any = c.cost;
      std::copy(x, x + kDims, best_any_x.begin());
    }
    if (c.feasible() && (!result.found_feasible || c.cost < result.cost.cost)) {
      result.found_feasible = true;
      result.best = p;
      result.cost = c;
    }
    if (options->progress)
      options->progress(
          {result.evaluations, options->budget, phase,
           result.found_feasible ? result.cost.cost : best_any,
           result.found_feasible ? result.best : with_gains(base, best_any_x.data())});
    return c;
  }
};

double nlopt_objective(unsigned n, const double* x, double* grad, void* data) {
  (void)n;
  (void)grad;  // derivative-free
  return static_cast<Search*>(data)->evaluate(x);
}

}  // namespace

namespace {

using Point = std::array<double, kDims>;

// The coarse grid around x0 (evaluated already): offsets -1 .. 1 of log(spread) per gain; the
// Search keeps the best point.
void grid_phase(Search& s, const Point& x0) {
  const double span = std::log(s.options->spread);
  const int g = s.options->grid;
  int total = 1;
  for (int d = 0; d < kDims; ++d) total *= g;
  for (int idx = 0; idx < total; ++idx) {
    Point x = x0;
    int rest = idx;
    for (int d = 0; d < kDims; ++d) {
      const int i = rest % g;
      rest /= g;
      x[d] += g == 1 ? 0.0 : span * (2.0 * i / (g - 1) - 1.0);
    }
    if (x != x0) s.evaluate(x.data());
  }
}

// One NLopt run of `algorithm` from x within [lo, hi], at most `evaluations`; x ends at its
// best point. Throws on an NLopt failure.
void nlopt_phase(Search& s, nlopt_algorithm algorithm, Point& x, const Point& lo, const Point& hi,
                 const Point& step, int evaluations) {
  nlopt_opt opt = nlopt_create(algorithm, kDims);
  if (!opt) throw std::runtime_error("tune: nlopt_create failed");
  nlopt_set_lower_bounds(opt, lo.data());
  nlopt_set_upper_bounds(opt, hi.data());
  nlopt_set_initial_step(opt, step.data());
  nlopt_set_min_objective(opt, nlopt_objective, &s);
  nlopt_set_maxeval(opt, evaluations);
  nlopt_set_xtol_rel(opt, 1e-4);
  double f = 0.0;
  const nlopt_result rc = nlopt_optimize(opt, x.data(), &f);
  nlopt_destroy(opt);
  if (rc < 0 && rc != NLOPT_ROUNDOFF_LIMITED)
    throw std::runtime_error(
        fmt::format("tune: {} failed (nlopt code {})", s.phase, static_cast<int>(rc)));
}

// The best feasible point seen so far, in log gains (else the best of any).
Point best_point(const Search& s) {
  if (!s.result.found_feasible) return s.best_any_x;
  const control::PiConfig& b = s.result.best;
  return {std::log(b.kvp), std::log(b.kvi), std::log(b.kcp), std::log(b.kci)};
}

}  // namespace

TuneResult tune_pi(const control::PiConfig& start, const std::vector<Scenario>& cases,
                   const TuneOptions& options) {
  if (Status e = validate(options); !e.ok()) throw std::invalid_argument("tune: " + e.message());
  if (Status e = control::validate(start); !e.ok())
    throw std::invalid_argument("tune: " + e.message());
  if (cases.empty()) throw std::invalid_argument("tune: no cases to tune on");
  for (double g : {start.kvp, start.kvi, start.kcp, start.kci})
    if (!(g > 0.0)) throw std::invalid_argument("tune: start gains must be > 0 (log search)");
  const bool global = options.search == TuneSearch::kGlobal;
  Search s{&cases, &options, start, {}, global ? "global" : "grid"};
  const Point x0{std::log(start.kvp), std::log(start.kvi), std::log(start.kcp),
                 std::log(start.kci)};
  s.result.start_cost = s.evaluate_cost(x0.data());  // the first evaluation
  Point lo, hi, step;
  if (global) {
    for (int d = 0; d < kDims; ++d) {
      lo[d] = std::log(kGainRanges[d][0]);
      hi[d] = std::log(kGainRanges[d][1]);
      step[d] = 0.25 * (hi[d] - lo[d]);
    }
    Point x = x0;
    for (int d = 0; d < kDims; ++d) x[d] = std::clamp(x[d], lo[d], hi[d]);
    nlopt_srand(options.seed);
    nlopt_phase(s, NLOPT_GN_CRS2_LM, x, lo, hi, step,
                static_cast<int>(options.global_share * options.budget) - 1);
  } else {
    const double span = std::log(options.spread);
    grid_phase(s, x0);
    for (int d = 0; d < kDims; ++d) {
      lo[d] = x0[d] - 2.0 * span;
      hi[d] = x0[d] + 2.0 * span;
    }
  }
  // Nelder-Mead from the best point so far, within the same box.
  const int left = options.budget - s.result.evaluations;
  if (left > kDims + 1) {
    s.phase = "nelder-mead";
    Point x = best_point(s);
    for (int d = 0; d < kDims; ++d) {
      x[d] = std::clamp(x[d], lo[d], hi[d]);
      step[d] = global ? 0.2 : 0.5 * std::log(options.spread);
    }
    nlopt_phase(s, NLOPT_LN_NELDERMEAD, x, lo, hi, step, left);
  }
  return s.result;
}

}  // namespace buckrl::eval
