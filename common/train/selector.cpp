#include "train/selector.hpp"

#include <fmt/format.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include "eval/baselines.hpp"
#include "eval/runner.hpp"
#include "rl/checkpoint.hpp"
#include "train/policy_io.hpp"

namespace buckrl::train {

namespace fs = std::filesystem;

eval::Scenario with_run_effects(eval::Scenario s, const config::RunConfig& c,
                                const sim::PlantParams& plant,
                                const sim::PlatformConfig& platform) {
  if (config::models_parasitics(c)) s = eval::with_parasitics(s, plant);
  if (config::models_platform(c)) s.platform = platform;
  return s;
}

sim::SimulatorOptions validation_options() {
  sim::SimulatorOptions opt;
  opt.integrator = sim::IntegratorKind::kRk4;  // fast; agrees with CVODE to ~1e-3 V
  opt.observe_per_segment = 1;
  return opt;
}

double validation_iae(const eval::Scenario& s, const eval::Evaluated& e) {
  double score = 0.0;
  for (const auto& ev : e.metrics.events) score += ev.reached ? ev.iae_v_s : 0.0;
  // A collapse costs as if the output sat 100 V off for the rest of the scenario.
  if (e.run.status != eval::RunStatus::kOk && !e.run.trace.empty())
    score += s.vref_v * (s.t_end_s - e.run.trace.back().t_s);
  return score;
}

double validation_total_iae(const std::vector<eval::Scenario>& scenarios,
                            control::Controller& policy) {
  double score = 0.0;
  for (const auto& s : scenarios)
    score += validation_iae(s, eval::evaluate(s, policy, validation_options()));
  return score;
}

CheckpointSelector::CheckpointSelector(const config::RunConfig& c, std::string resolved_toml,
                                       const std::string& run_dir, std::uint64_t start_updates)
    : c_(c),
      resolved_(std::move(resolved_toml)),
      best_path_((fs::path(run_dir) / "best.ckpt").string()),
      every_(c.train.validate_every_updates),
      last_(start_updates),
      seeds_(c.train.validation_noise_seeds),
      best_score_(std::numeric_limits<double>::infinity()) {
  for (const auto& name : c.train.validation_scenarios) {
    scenarios_.push_back(with_run_effects(eval::load_scenario(name), c));
    pi_metrics_.emplace_back();
    strongest_metrics_.emplace_back();
    for (int k = 0; k < seeds_; ++k) {
      const eval::Scenario s = eval::with_noise_seed(scenarios_.back(), k);
      pi_metrics_.back().push_back(eval::evaluate_pi(s, validation_options()).metrics);
      strongest_metrics_.back().push_back(
          eval::evaluate_baseline(c.train.strongest_baseline, s, validation_options()).metrics);
    }
  }
  if (!enabled()) return;
  const fs::path csv = fs::path(run_dir) / "validation.csv";
  // A resumed run appends to its folder's log and keeps its best: the first validation after
  // the resume must beat the best before it to replace best.ckpt.
  if (start_updates > 0 && fs::exists(csv) && fs::exists(best_path_)) {
    best_score_ = best_logged_score(csv.string());
    log_.open(csv, std::ios::app);
  } else {
    log_.open(csv);
    log_ << "updates,env_steps,score,losses_to_pi,losses_to_strongest,iae_v_s,best\n";
  }
}

namespace {

/// Metrics `candidate` loses to `baseline` over their paired noise streams; a run that stopped
/// early loses every metric the baseline has, and one more.
int metrics_lost(const std::vector<eval::Metrics>& candidate,
                 const std::vector<eval::Metrics>& baseline) {
  // On one pair compare_over_seeds is compare_metrics; incomplete, it lists no metrics.
  const eval::Comparison all = eval::compare_over_seeds(candidate, baseline);
  if (all.complete) return all.losses;
  return static_cast<int>(eval::compare_metrics(candidate[0], baseline[0]).metrics.size()) + 1;
}

}  // namespace

double best_logged_score(const std::string& csv_path) {
  std::ifstream f(csv_path);
  std::string line;
  std::getline(f, line);  // header
  double best = std::numeric_limits<double>::infinity();
  while (std::getline(f, line)) {
    // updates,env_steps,score,losses_to_pi,losses_to_strongest,iae_v_s,best
    std::stringstream row(line);
    std::string field[7];
    int n = 0;
    while (n < 7 && std::getline(row, field[n], ',')) ++n;
    if (n == 7 && field[6] == "1") best = std::min(best, std::strtod(field[2].c_str(), nullptr));
  }
  return best;
}

void CheckpointSelector::maybe_validate(const rl::Dqn& dqn, std::uint64_t env_steps) {
  if (enabled() && dqn.updates() - last_ >= every_) validate(dqn, env_steps);
}

void CheckpointSelector::validate(const rl::Dqn& dqn, std::uint64_t env_steps) {
  if (!enabled() || dqn.updates() == 0) return;
  last_ = dqn.updates();
  auto policy = greedy_policy(c_, dqn.online());
  double iae = 0.0;
  int losses = 0, losses_strongest = 0;
  for (std::size_t k = 0; k < scenarios_.size(); ++k) {
    std::vector<eval::Metrics> runs;
    for (int j = 0; j < seeds_; ++j) {
      const eval::Scenario s = eval::with_noise_seed(scenarios_[k], j);
      const eval::Evaluated e = eval::evaluate(s, *policy, validation_options());
      iae += validation_iae(s, e) / seeds_;
      runs.push_back(e.metrics);
    }
    losses += metrics_lost(runs, pi_metrics_[k]);
    losses_strongest += metrics_lost(runs, strongest_metrics_[k]);
  }
  const double score = 1e4 * losses + 100.0 * losses_strongest + iae;
  const bool better = score < best_score_;
  if (better) {
    best_score_ = score;
    rl::CheckpointMeta meta;
    meta.env_steps = env_steps;
    meta.config_toml = resolved_;
    rl::save_checkpoint(best_path_, dqn, meta, nullptr);
  }
  // The score exactly (shortest round-trip form): a resume reads the best back from here.
  log_ << fmt::format("{},{},{},{},{},{:.6g},{}\n", dqn.updates(), env_steps, score, losses,
                      losses_strongest, iae, better ? 1 : 0);
  log_.flush();
}

bool CheckpointSelector::has_best() const { return fs::exists(best_path_); }

}  // namespace buckrl::train
