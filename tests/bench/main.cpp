// buckrl-bench: every benchmark, then a summary with ratios against the issues' targets and
// against baselines measured in the same run.
#include <benchmark/benchmark.h>
#include <fmt/format.h>

#include <algorithm>
#include <map>
#include <string>
#include <vector>

namespace {

/// Keeps each run's time and rate for the summary: with --benchmark_repetitions=N the median
/// of the N (with --benchmark_enable_random_interleaving=true the benchmarks' repetitions take
/// turns, so a burst of load on a shared machine hits them alike).
class Collector : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    for (const Run& r : runs) {
      if (r.run_type != Run::RT_Iteration) continue;  // the aggregates: computed here instead
      const auto it = r.counters.find("items_per_second");
      rate[r.benchmark_name()].push_back(it != r.counters.end() ? double(it->second) : 0.0);
      // Per-iteration real time in seconds, whatever the display unit.
      seconds[r.benchmark_name()].push_back(r.GetAdjustedRealTime() /
                                            benchmark::GetTimeUnitMultiplier(r.time_unit));
    }
    ConsoleReporter::ReportRuns(runs);
  }
  double r(const std::string& n) const { return median(rate, n); }
  double s(const std::string& n) const { return median(seconds, n); }

 private:
  using Samples = std::map<std::string, std::vector<double>>;
  static double median(const Samples& m, const std::string& n) {
    const auto it = m.find(n);
    if (it == m.end() || it->second.empty()) return 0.0;
    std::vector<double> v = it->second;
    std::sort(v.begin(), v.end());
    const std::size_t k = v.size() / 2;
    return v.size() % 2 ? v[k] : 0.5 * (v[k - 1] + v[k]);
  }
  Samples rate, seconds;
};

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  Collector c;
  benchmark::RunSpecifiedBenchmarks(&c);
  fmt::print("\nsummary (one core)\n");
  const double rk4 = c.r("BM_Scalar/integrator:2/fidelity:0");
  const double hand = c.r("BM_HandSoaRk4");
  for (int k : {0, 1}) {
    const char* kernel = k == 0 ? "rk4" : "taylor5";
    const double big = c.r(fmt::format("BM_Batched/envs:4096/fidelity:0/integrator:{}", k));
    if (big > 0)
      fmt::print(
          "  batched {} switched, 4096 envs: {:.2f} M env-periods/s = {:.2f} x the 10 M/s "
          "target, {:.1f} x scalar RK4\n",
          kernel, big / 1e6, big / 10e6, rk4 > 0 ? big / rk4 : 0.0);
    if (hand > 0 && big > 0)
      fmt::print(
          "  batched {} switched, 4096 envs, against a hand-written SoA RK4 of the same model "
          "built the same way: {:.2f} x (target >= 1.5 x)\n",
          kernel, big / hand);
    for (int f : {0, 1}) {
      const double off = c.r(fmt::format("BM_Batched/envs:4096/fidelity:{}/integrator:{}", f, k));
      const double on = c.r(fmt::format("BM_BatchedParasitics/fidelity:{}/integrator:{}", f, k));
      if (off > 0 && on > 0)
        fmt::print(
            "  batched {} {}, 4096 envs, parasitics on: {:.2f} M env-periods/s = {:.0f} % of "
            "off (target >= 80 %)\n",
            kernel, f == 0 ? "switched" : "averaged", on / 1e6, 100.0 * on / off);
    }
  }
  const double big = c.r("BM_Batched/envs:4096/fidelity:0/integrator:0");
  for (const char* n : {"BM_Scalar/integrator:0/fidelity:0", "BM_Scalar/integrator:1/fidelity:0",
                        "BM_Scalar/integrator:2/fidelity:0", "BM_Scalar/integrator:2/fidelity:1"})
    if (c.r(n) > 0)
      fmt::print("  {:<36} {:>9.3f} us/period, {:.1f} x slower than batched rk4\n", n, 1e6 / c.r(n),
                 big > 0 ? big / c.r(n) : 0.0);
  if (c.s("BM_CvodePaper900w/iterations:3") > 0)
    fmt::print("  CVODE reference, paper-900w: {:.3f} s per run (target: well under 1 s)\n",
               c.s("BM_CvodePaper900w/iterations:3"));
  struct U {
    const char* name;
    const char* what;
    double target_ms, torch_ms;
  };
  for (const U& u :
       {U{"BM_DqnUpdate/critic:0/actions:18", "paper critic, default 18 actions", 0.1, 2.4},
        U{"BM_DqnUpdate/critic:0/actions:12", "paper critic, 12 duty actions", 0.1, 2.4},
        U{"BM_DqnUpdate/critic:1/actions:12", "MLP 64-64, 12 actions", 1.0, 4.5}}) {
    const double ms = c.s(u.name) * 1e3;
    if (ms > 0)
      fmt::print(
          "  DQN update, {:<32} {:.4f} ms = {:.2f} x the {:.1f} ms target; PyTorch 1.13 reference "
          "{:.1f} ms / this = {:.0f} x\n",
          u.what, ms, u.target_ms / ms, u.target_ms, u.torch_ms, u.torch_ms / ms);
  }
  if (c.s("BM_PaperScoreAll/naive:1") > 0)
    fmt::print(
        "  paper critic, score all actions of 256 states: shared state path {:.1f} us, per-action "
        "passes {:.1f} us ({:.1f} x)\n",
        c.s("BM_PaperScoreAll/naive:0") * 1e6, c.s("BM_PaperScoreAll/naive:1") * 1e6,
        c.s("BM_PaperScoreAll/naive:1") / c.s("BM_PaperScoreAll/naive:0"));
  if (c.s("BM_ReplaySample") > 0)
    fmt::print(
        "  replay 1e6: sample 256 in {:.1f} us ({:.2f} x the 20 us target), insert {:.2f} M/s, "
        "priority update {:.2f} M/s\n",
        c.s("BM_ReplaySample") * 1e6, 20e-6 / c.s("BM_ReplaySample"), c.r("BM_ReplayInsert") / 1e6,
        c.r("BM_ReplayUpdatePriorities") / 1e6);
  benchmark::Shutdown();
  return 0;
}
