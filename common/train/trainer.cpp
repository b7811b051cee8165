#include "train/trainer.hpp"

#include <fmt/format.h>

#include <chrono>
#include <cstdio>
#include <deque>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>

#include "eval/baselines.hpp"
#include "eval/metrics.hpp"
#include "eval/report.hpp"
#include "eval/runner.hpp"
#include "rl/checkpoint.hpp"
#include "rl/collector.hpp"
#include "rl/converter_env.hpp"
#include "rl/dqn.hpp"
#include "rl/nstep.hpp"
#include "rl/policy.hpp"
#include "rl/replay.hpp"
#include "train/policy_io.hpp"
#include "train/selector.hpp"

namespace buckrl::train {

namespace fs = std::filesystem;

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

std::string format_curves_row(const CurvesRow& r) {
  return fmt::format("{},{},{:.3f},{:.1f},{:.1f},{:.6g},{:.6g},{},{:.6g},{:.4f},{},{:.6g}\n",
                     r.env_steps, r.updates, r.wall_s, r.env_steps_per_s, r.updates_per_s,
                     r.means.loss, r.means.mean_q, r.episodes, r.mean_return, r.epsilon,
                     r.replay_size, r.means.grad_norm);
}

rl::LearnerCoreConfig learner_core_config(const config::RunConfig& c) {
  rl::LearnerCoreConfig l;
  l.dqn = c.dqn;
  l.replay = c.replay;
  l.replay_seed = c.seed + 7777;
  l.batch_size = c.train.batch_size;
  l.updates_per_insert = c.train.updates_per_insert;
  l.min_replay = c.train.min_replay;
  return l;
}

namespace {

void write_text(const fs::path& p, const std::string& text) {
  std::ofstream f(p);
  f << text;
  if (!f) throw std::runtime_error(fmt::format("cannot write {}", p.string()));
}

}  // namespace

void plot_curves(const std::string& csv_path, const std::string& png_path) {
  const fs::path csv(csv_path), png(png_path);
  const std::string gp = fmt::format(
      "set terminal pngcairo size 1200,800 font 'Sans,10'\nset output '{1}'\n"
      "set datafile separator ','\nset key autotitle columnhead\nset grid\n"
      "set multiplot layout 2,2 title 'buckrl training curves'\n"
      "set xlabel 'env steps'\n"
      "plot '{0}' using 1:9 with lines lw 2 title 'mean episode return'\n"
      "set logscale y\nplot '{0}' using 1:6 with lines lw 2 title 'TD loss'\nunset logscale y\n"
      "plot '{0}' using 1:7 with lines lw 2 title 'mean Q'\n"
      "plot '{0}' using 1:10 with lines lw 2 title 'epsilon', '{0}' using 1:($11/1e6) with lines "
      "lw 2 title 'replay size (M)'\n"
      "unset multiplot\n",
      csv.string(), png.string());
  const fs::path script = png.string() + ".gp";
  write_text(script, gp);
  const int rc = std::system(fmt::format("gnuplot '{}' 2>/dev/null", script.string()).c_str());
  fs::remove(script);
  if (rc != 0) fmt::print(stderr, "buckrl: warning: gnuplot could not draw {}\n", png.string());
}

TrainSummary train_local(const config::RunConfig& c, const TrainOptions& o) {
  const auto t0 = std::chrono::steady_clock::now();
  auto elapsed = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  const fs::path run(o.run_dir);
  fs::create_directories(run);
  const std::string resolved = config::to_toml(c);
  write_text(run / "config.toml", resolved);

  const rl::ActionSpace actions(c.actions);
  const rl::Architecture arch = config::architecture(c);
  rl::LearnerCore core(learner_core_config(c), rl::make_critic(arch, actions.features(), c.seed));
  rl::Dqn& dqn = core.dqn();
  rl::PrioritizedReplay& replay = core.replay();
  std::uint64_t env_steps = 0;
  if (!o.resume.empty()) {
    const rl::CheckpointMeta m = rl::load_checkpoint(o.resume, dqn, &replay);
    env_steps = m.env_steps;
    if (!o.quiet)
      fmt::print(stderr, "resumed {}: {} updates, {} env steps, replay {}\n", o.resume, m.updates,
                 m.env_steps, replay.size());
  }
  rl::ConverterEnv env(c.env, c.observation, c.reward, actions, c.plant, c.randomize, c.vref_v,
                       c.seed + (env_steps > 0 ? env_steps : 0));
  rl::ExperienceCollector collector(env, c.dqn.n_step, c.dqn.gamma, c.seed ^ 0xabcdefULL);

  const fs::path ckpt = run / "policy.ckpt";
  auto save = [&] {
    rl::CheckpointMeta meta;
    meta.env_steps = env_steps;
    meta.config_toml = resolved;
    rl::save_checkpoint(ckpt.string(), dqn, meta, c.train.checkpoint_replay ? &replay : nullptr);
  };
  CheckpointSelector selector(c, resolved, run.string(), dqn.updates());

  std::ofstream curves(run / "curves.csv");
  curves << kCurvesHeader << "\n";

  const std::uint64_t resumed_steps = env_steps;
  std::uint64_t last_log = env_steps, last_ckpt_update = dqn.updates();
  double last_log_t = 0.0;
  std::uint64_t last_log_updates = dqn.updates();
  TrainSummary sum;

  auto epsilon = [&] {
    if (c.train.epsilon_decay_steps == 0) return c.train.epsilon_end;
    const double f = std::min(1.0, static_cast<double>(env_steps) / c.train.epsilon_decay_steps);
    return c.train.epsilon_start + f * (c.train.epsilon_end - c.train.epsilon_start);
  };

  while (env_steps < c.train.total_env_steps) {
    if (o.stop && o.stop->load()) break;
    if (c.train.time_limit_s > 0.0 && elapsed() > c.train.time_limit_s) break;
    const double eps = epsilon();
    const rl::CollectedStep& got = collector.step(dqn.online(), eps);
    for (int k = 0; k < got.size; ++k)
      if (const rl::Status s = core.insert(got.view(k)); !s.ok)
        throw std::runtime_error("replay insert: " + s.message);
    env_steps = resumed_steps + collector.env_steps();
    // Train only as much as the inserts paid for, once the replay is warm (rl::RateLimiter).
    const rl::Status st = core.train(std::numeric_limits<int>::max(), [&](std::uint64_t updates) {
      selector.maybe_validate(dqn, env_steps);
      if (c.train.checkpoint_every_updates > 0 &&
          updates - last_ckpt_update >= c.train.checkpoint_every_updates) {
        save();
        last_ckpt_update = updates;
        replay.check_and_rebuild();
      }
    });
    if (!st.ok) throw std::runtime_error(st.message);

    if (env_steps - last_log >= c.train.log_every_steps || env_steps >= c.train.total_env_steps) {
      const double now = elapsed();
      const double dt = std::max(now - last_log_t, 1e-9);
      const double mean_ret = collector.mean_return();
      const double sps = (env_steps - last_log) / dt;
      const double ups = (dqn.updates() - last_log_updates) / dt;
      const rl::UpdateMeans means = core.take_means();
      const double loss = means.loss, mq = means.mean_q;
      curves << format_curves_row({env_steps, dqn.updates(), collector.episodes(), replay.size(),
                                   now, sps, ups, means, mean_ret, eps});
      curves.flush();
      if (!o.quiet)
        fmt::print(
            stderr,
            "[{:7.1f}s] steps {:>9}  {:>8.0f} steps/s  updates {:>7} ({:>6.0f}/s)  loss {:9.3g}  "
            "Q {:8.3f}  return {:9.2f}  eps {:.3f}  replay {}\n",
            now, env_steps, sps, dqn.updates(), ups, loss, mq, mean_ret, eps, replay.size());
      sum.last_mean_return = mean_ret;
      last_log = env_steps;
      last_log_t = now;
      last_log_updates = dqn.updates();
    }
  }
  curves.close();
  save();
  selector.validate(dqn, env_steps);
  plot_curves((run / "curves.csv").string(), (run / "curves.png").string());
  sum.env_steps = env_steps;
  sum.updates = dqn.updates();
  sum.wall_s = elapsed();
  sum.env_steps_per_s = env_steps / std::max(sum.wall_s, 1e-9);
  sum.updates_per_s = dqn.updates() / std::max(sum.wall_s, 1e-9);
  sum.episodes = collector.episodes();
  sum.checkpoint = ckpt.string();
  sum.best_checkpoint = selector.has_best() ? selector.best_path() : ckpt.string();
  sum.best_validation_score = selector.best_score();
  if (o.evaluate && !o.eval_scenarios.empty()) {
    const std::string table =
        evaluate_against_pi(sum.best_checkpoint, o.eval_scenarios, (run / "eval").string());
    if (!o.quiet) fmt::print("{}", table);
  }
  return sum;
}

std::string evaluate_against_pi(const std::string& policy_ckpt,
                                const std::vector<std::string>& scenarios,
                                const std::string& out_dir) {
  fs::create_directories(out_dir);
  std::string table;
  auto policy = load_policy(policy_ckpt);  // reset by every run
  for (const auto& name : scenarios) {
    const eval::Scenario s = eval::load_scenario(name);
    const std::vector<eval::Evaluated> results{
        eval::evaluate(s, *policy, {}), eval::evaluate_pi(s, {}),
        eval::evaluate_baseline(eval::kStrongestBaseline, s, {})};
    const fs::path base = fs::path(out_dir) / name;
    eval::plot_runs(base.string() + ".png", s, results, {});
    write_text(base.string() + ".json", eval::to_json(s, results).dump(2) + "\n");
    table += eval::format_table(s, results) + eval::format_verdicts(results);
  }
  write_text(fs::path(out_dir) / "summary.txt", table);
  return table;
}

}  // namespace buckrl::train
