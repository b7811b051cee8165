#include "eval/compare.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace buckrl::eval {
namespace {

constexpr double kNever = std::numeric_limits<double>::infinity();

double or_never(const std::optional<double>& v) { return v ? *v : kNever; }

int outcome(double candidate, double baseline, double tolerance) {
  if (candidate == baseline) return 0;  // also never == never
  if (std::isinf(candidate) || std::isinf(baseline)) return candidate < baseline ? 1 : -1;
  if (std::abs(candidate - baseline) <= tolerance) return 0;
  return candidate < baseline ? 1 : -1;
}

}  // namespace

Comparison compare_metrics(const Metrics& candidate, const Metrics& baseline,
                           const CompareTolerances& tol) {
  Comparison c;
  c.complete =
      candidate.complete && baseline.complete && candidate.events.size() == baseline.events.size();
  const std::size_t n = std::min(candidate.events.size(), baseline.events.size());
  for (std::size_t k = 0; k < n; ++k) {
    const EventMetrics& a = candidate.events[k];
    const EventMetrics& b = baseline.events[k];
    if (!a.reached || !b.reached) {
      c.complete = false;
      continue;
    }
    const std::string label = event_label(a);
    auto record = [&](const char* metric, double x, double y, int o) {
      c.metrics.push_back({label, metric, x, y, o});
      (o > 0 ? c.wins : o < 0 ? c.losses : c.ties) += 1;
    };
    auto add = [&](const char* metric, double x, double y, double t) {
      record(metric, x, y, outcome(x, y, t));
    };
    add("peak_v", a.peak_deviation_v, b.peak_deviation_v,
        std::max({tol.voltage_v, a.peak_resolution_v, b.peak_resolution_v}));
    if (a.kind == "startup")
      add("rise_s", or_never(a.rise_time_s), or_never(b.rise_time_s), tol.time_s);
    add("settle_1pct_s", or_never(a.settling_1pct_s), or_never(b.settling_1pct_s), tol.time_s);
    const double fine_a = or_never(a.settling_0p2pct_s), fine_b = or_never(b.settling_0p2pct_s);
    record(
        "settle_0p2pct_s", fine_a, fine_b,
        a.fine_band_unresolved || b.fine_band_unresolved ? 0 : outcome(fine_a, fine_b, tol.time_s));
    if (a.window_complete && b.window_complete) {
      // Within the sensor's error floor and below the noise's ripple floor every controller is
      // as good as its sensor lets it be: those parts tie (both floors are 0 when ideal).
      auto beyond = [](double x, double floor) { return floor > 0 ? std::max(x - floor, 0.0) : x; };
      add("abs_ss_error_v", beyond(std::abs(a.ss_mean_error_v), a.sensor_error_floor_v),
          beyond(std::abs(b.ss_mean_error_v), b.sensor_error_floor_v), tol.voltage_v);
      auto floored = [](const EventMetrics& e) {
        return e.noise_ripple_floor_v > 0
                   ? std::max(e.ss_ripple_pp_v, e.ripple_floor_v + e.noise_ripple_floor_v)
                   : e.ss_ripple_pp_v;
      };
      add("ripple_v", floored(a), floored(b), tol.voltage_v);
    } else {
      c.complete = false;
    }
    add("iae_v_s", a.iae_v_s, b.iae_v_s, tol.iae_rel * std::max(a.iae_v_s, b.iae_v_s));
    // The current rating is a constraint, not an objective: a lower peak within it is no
    // better (a faster transient needs more current), a peak beyond it loses whatever else
    // is better. When both break it, neither loses it to the other: a policy that holds the
    // law's start-up broke the rating no more than the law did.
    record("current_limit", a.peak_il_a, b.peak_il_a,
           a.current_violation == b.current_violation ? 0
           : a.current_violation                      ? -1
                                                      : 1);
  }
  return c;
}

int seed_quorum(int pairs) { return pairs - pairs / 4; }

Comparison compare_over_seeds(const std::vector<Metrics>& candidate,
                              const std::vector<Metrics>& baseline, const CompareTolerances& tol) {
  if (candidate.empty() || candidate.size() != baseline.size()) {
    Comparison c;
    c.complete = false;
    return c;
  }
  std::vector<Comparison> pairs;
  for (std::size_t k = 0; k < candidate.size(); ++k)
    pairs.push_back(compare_metrics(candidate[k], baseline[k], tol));
  Comparison c;
  c.complete = true;
  for (const Comparison& p : pairs)
    c.complete = c.complete && p.complete && p.metrics.size() == pairs[0].metrics.size();
  if (!c.complete) return c;
  const int n = static_cast<int>(pairs.size()), quorum = seed_quorum(n);
  for (std::size_t m = 0; m < pairs[0].metrics.size(); ++m) {
    MetricComparison out = pairs[0].metrics[m];
    int better = 0, worse = 0;
    out.candidate = out.baseline = 0.0;
    for (const Comparison& p : pairs) {
      better += p.metrics[m].outcome > 0;
      worse += p.metrics[m].outcome < 0;
      out.candidate += p.metrics[m].candidate / n;
      out.baseline += p.metrics[m].baseline / n;
    }
    out.outcome = better >= quorum ? 1 : worse >= quorum ? -1 : 0;
    (out.outcome > 0 ? c.wins : out.outcome < 0 ? c.losses : c.ties) += 1;
    c.metrics.push_back(out);
  }
  return c;
}

int Comparison::current_violations() const {
  return static_cast<int>(std::count_if(metrics.begin(), metrics.end(), [](const auto& m) {
    return m.metric == "current_limit" && m.outcome < 0;
  }));
}

std::string Comparison::summary(const std::string& baseline_name) const {
  if (!complete)
    return fmt::format("not comparable with the {}: a run stopped early", baseline_name);
  if (beats_on_every_metric())
    return fmt::format("beats the {} on every metric ({} better, {} tied within tolerance)",
                       baseline_name, wins, ties);
  if (losses == 0 && wins == 0)
    return fmt::format("ties the {} on all {} metrics within tolerance", baseline_name, ties);
  auto value = [](double v) {
    return std::isinf(v) ? std::string("never") : fmt::format("{:.4g}", v);
  };
  std::string lost;
  for (const auto& m : metrics)
    if (m.outcome < 0)
      lost += fmt::format("{}{} {} ({} vs {})", lost.empty() ? "" : "; ", m.event, m.metric,
                          value(m.candidate), value(m.baseline));
  return fmt::format("loses to the {} on {} of {} metrics ({} better, {} tied): {}", baseline_name,
                     losses, metrics.size(), wins, ties, lost);
}

}  // namespace buckrl::eval
