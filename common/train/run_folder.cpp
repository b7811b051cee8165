#include "train/run_folder.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <sstream>
#include <stdexcept>

#include "eval/baselines.hpp"
#include "eval/report.hpp"
#include "eval/runner.hpp"
#include "rl/checkpoint.hpp"
#include "train/policy_io.hpp"

namespace buckrl::train {

namespace fs = std::filesystem;

namespace {

// "cannot write NAME: CAUSE", the cause from errno when the stream set one (a full disk says
// "No space left on device").
std::runtime_error write_error(const std::string& name) {
  return std::runtime_error(errno ? fmt::format("cannot write {}: {}", name, std::strerror(errno))
                                  : fmt::format("cannot write {}", name));
}

void write_text(const fs::path& p, const std::string& text) {
  errno = 0;
  std::ofstream f(p);
  f << text;
  f.flush();
  if (!f) throw write_error(p.string());
}

std::ofstream open_csv(const fs::path& p, const char* header) {
  errno = 0;
  std::ofstream f(p);
  f << header << std::endl;
  if (!f) throw write_error(p.string());
  return f;
}

// Half-written checkpoints of a crashed run (the atomic save writes NAME.tmp, then renames).
void remove_stale_tmp(const fs::path& dir) {
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec))
    if (e.path().extension() == ".tmp" && e.is_regular_file(ec)) {
      fmt::print(stderr, "buckrl: removing {} (left by a run that stopped mid-write)\n",
                 e.path().string());
      fs::remove(e.path(), ec);
    }
}

void flush_or_throw(std::ofstream& f, const char* name) {
  errno = 0;
  f.flush();
  if (!f) throw write_error(name);
}

}  // namespace

std::string format_curves_row(const CurvesRow& r) {
  return fmt::format("{},{},{:.3f},{:.1f},{:.1f},{:.6g},{:.6g},{},{:.6g},{:.4f},{},{:.6g}\n",
                     r.env_steps, r.updates, r.wall_s, r.env_steps_per_s, r.updates_per_s,
                     r.means.loss, r.means.mean_q, r.episodes, r.mean_return, r.epsilon,
                     r.replay_size, r.means.grad_norm);
}

namespace {

std::vector<std::string> split_csv(const std::string& row) {
  std::vector<std::string> fields;
  std::size_t at = 0;
  for (std::size_t comma; (comma = row.find(',', at)) != std::string::npos; at = comma + 1)
    fields.push_back(row.substr(at, comma - at));
  fields.push_back(row.substr(at));
  return fields;
}

// The wall_s of curves.csv's last row (by the file's own header), 0 if there is none or it
// is torn (a crash mid-write): the clock then starts again rather than the run failing.
double last_wall_s(const fs::path& curves_csv) {
  std::ifstream in(curves_csv);
  std::string header, line, last;
  std::getline(in, header);
  while (std::getline(in, line))
    if (!line.empty()) last = line;
  const std::vector<std::string> names = split_csv(header), values = split_csv(last);
  const auto it = std::find(names.begin(), names.end(), "wall_s");
  const auto k = static_cast<std::size_t>(it - names.begin());
  if (it == names.end() || k >= values.size()) return 0.0;
  try {
    return std::stod(values[k]);
  } catch (const std::exception&) {
    return 0.0;
  }
}

}  // namespace

RunFolder::RunFolder(const config::RunConfig& c, const std::string& dir,
                     std::uint64_t start_updates)
    : c_(c),
      dir_(dir),
      resolved_((fs::create_directories(dir), config::to_toml(c))),
      ckpt_((fs::path(dir) / "policy.ckpt").string()),
      weights_((fs::path(dir) / "weights.ckpt").string()),
      selector_(c, resolved_, dir, start_updates),
      last_ckpt_(start_updates),
      last_check_(start_updates) {
  remove_stale_tmp(dir);
  write_text(fs::path(dir) / "config.toml", resolved_);
  const fs::path curves = fs::path(dir) / "curves.csv";
  if (start_updates > 0 && fs::exists(curves)) {  // a resumed run continues its curves
    wall_offset_s_ = last_wall_s(curves);
    curves_.open(curves, std::ios::app);
  } else {
    curves_ = open_csv(curves, kCurvesHeader);
  }
}

rl::CheckpointMeta RunFolder::meta(std::uint64_t env_steps) const {
  rl::CheckpointMeta m;
  m.env_steps = env_steps;
  m.config_toml = resolved_;
  return m;
}

std::string RunFolder::best_checkpoint() const {
  return selector_.has_best() ? selector_.best_path() : ckpt_;
}

void RunFolder::after_update(rl::LearnerCore& core, std::uint64_t env_steps) {
  selector_.maybe_validate(core.dqn(), env_steps);
  const std::uint64_t updates = core.dqn().updates();
  const std::uint64_t every = c_.train.checkpoint_every_updates;
  // The sum tree's float drift is corrected at least every 20 000 updates (the checkpoint
  // period it shared until checkpoints grew the replay): seeded runs stay as they were.
  if (every > 0 && updates - last_check_ >= std::min<std::uint64_t>(every, kTreeCheckEvery)) {
    core.replay().check_and_rebuild();
    last_check_ = updates;
  }
  const double weights_every = c_.train.weights_every_s;
  if (weights_every > 0 &&
      std::chrono::duration<double>(std::chrono::steady_clock::now() - last_weights_).count() >=
          weights_every) {
    rl::save_checkpoint(weights_, core.dqn(), meta(env_steps), nullptr);  // small: a few ms
    last_weights_ = std::chrono::steady_clock::now();
  }
  if (every > 0 && updates - last_ckpt_ >= every) {
    const rl::CheckpointMeta m = meta(env_steps);
    const double stall =
        writer_.save(ckpt_, core.dqn(), m, c_.train.checkpoint_replay ? &core.replay() : nullptr);
    stalls_.count += 1;
    stalls_.total_s += stall;
    stalls_.max_s = std::max(stalls_.max_s, stall);
    last_ckpt_ = updates;
    // Until a validation writes best.ckpt it is the last weights (without the replay): a run
    // killed before its first validation, or with validation off, still has one to evaluate.
    if (!std::isfinite(selector_.best_score()))
      rl::save_checkpoint(selector_.best_path(), core.dqn(), m, nullptr);
  }
}

void RunFolder::save_checkpoint(const rl::LearnerCore& core, std::uint64_t env_steps) const {
  rl::save_checkpoint(ckpt_, core.dqn(), meta(env_steps),
                      c_.train.checkpoint_replay ? &core.replay() : nullptr);
}

void RunFolder::append_curves(const CurvesRow& row) {
  CurvesRow r = row;
  r.wall_s += wall_offset_s_;  // a resumed run's clock goes on from the last row's
  curves_ << format_curves_row(r);
  flush_or_throw(curves_, "curves.csv");
}

const std::vector<PaperEval>& RunFolder::evaluate_paper(const rl::Critic& critic, double elapsed_s,
                                                        std::uint64_t updates,
                                                        std::uint64_t version) {
  if (paper_.empty()) {  // the PI's runs do not change: made once, at the first evaluation
    for (const auto& name : paper_scenarios())
      paper_.push_back(with_run_effects(eval::load_scenario(name), c_));
    for (const auto& s : paper_)
      paper_evals_.push_back({&s, {{}, eval::evaluate_pi(s, validation_options())}, {}});
    evals_ = open_csv(fs::path(dir_) / "evals.csv",
                      "elapsed_s,updates,weights_version,scenario,better,tied,worse,beats_pi");
  }
  auto policy = greedy_policy(c_, critic);
  for (PaperEval& e : paper_evals_) {
    e.results[0] = eval::evaluate(*e.scenario, *policy, validation_options());
    e.against_pi = eval::compare_metrics(e.results[0].metrics, e.results[1].metrics);
    evals_ << fmt::format("{:.1f},{},{},{},{},{},{},{}\n", elapsed_s, updates, version,
                          e.scenario->name, e.against_pi.wins, e.against_pi.ties,
                          e.against_pi.losses, e.against_pi.beats_on_every_metric() ? 1 : 0);
  }
  flush_or_throw(evals_, "evals.csv");
  return paper_evals_;
}

void RunFolder::finish(const rl::LearnerCore& core, std::uint64_t env_steps) {
  writer_.wait();
  save_checkpoint(core, env_steps);
  selector_.validate(core.dqn(), env_steps);
  if (!std::isfinite(selector_.best_score()))
    rl::save_checkpoint(selector_.best_path(), core.dqn(), meta(env_steps), nullptr);
  curves_.close();
  plot_curves((fs::path(dir_) / "curves.csv").string(), (fs::path(dir_) / "curves.png").string());
}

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
  try {
    eval::run_gnuplot(png.string() + ".gp", gp, png.string());
  } catch (const std::runtime_error&) {
    fmt::print(stderr, "buckrl: warning: gnuplot could not draw {}\n", png.string());
  }
}

std::string FinalReport::short_text(const std::string& out_dir) const {
  return verdicts + fmt::format("tables and plots: {}/summary.txt, {}/SCENARIO.png and .json\n",
                                out_dir, out_dir);
}

FinalReport evaluate_against_pi(const std::string& policy_ckpt,
                                const std::vector<std::string>& scenarios,
                                const std::string& out_dir) {
  fs::create_directories(out_dir);
  FinalReport report;
  auto policy = load_policy(policy_ckpt);    // reset by every run
  const auto laws = held_laws(policy_ckpt);  // what learning adds: the policy against them
  for (const auto& name : scenarios) {
    const eval::Scenario s = eval::load_scenario(name);
    std::vector<eval::Evaluated> results{eval::evaluate(s, *policy, {}), eval::evaluate_pi(s, {})};
    for (const char* b : eval::kPolicyBaselines)
      results.push_back(eval::evaluate_baseline(b, s, {}));
    for (const auto& law : laws) results.push_back(eval::evaluate(s, *law, {}));
    const fs::path base = fs::path(out_dir) / name;
    eval::plot_runs(base.string() + ".png", s, results, {});
    write_text(base.string() + ".json", eval::to_json(s, results).dump(2) + "\n");
    const std::string verdicts = eval::format_verdicts(results);
    report.tables += eval::format_table(s, results) + verdicts;
    std::istringstream lines(verdicts);
    for (std::string line; std::getline(lines, line);)
      if (line.starts_with(results[0].run.controller + ":") ||
          line.starts_with(results[0].run.controller + " against ")) {
        // The count only; which metrics are lost is in summary.txt.
        if (const auto detail = line.find("): "); detail != std::string::npos)
          line.resize(detail + 1);
        report.verdicts += fmt::format("{}: {}\n", name, line);
      }
  }
  write_text(fs::path(out_dir) / "summary.txt", report.tables);
  return report;
}

rl::CheckpointMeta resume_from(const std::string& path, rl::LearnerCore& core, std::string& note) {
  rl::CheckpointMeta m = rl::load_checkpoint(path, core.dqn(), &core.replay());
  note = fmt::format("{}: {} updates, {} env steps, {}", path, m.updates, m.env_steps,
                     m.has_replay ? fmt::format("replay of {} transitions", core.replay().size())
                                  : std::string("no replay"));
  const fs::path weights = fs::path(path).parent_path() / "weights.ckpt";
  if (fs::absolute(weights) == fs::absolute(path) || !fs::exists(weights)) return m;
  const rl::CheckpointMeta w = rl::read_checkpoint_meta(weights.string());
  if (w.updates <= m.updates) return m;
  const rl::CheckpointMeta loaded = rl::load_checkpoint(weights.string(), core.dqn(), nullptr);
  note += fmt::format("; then the newer {}: weights at {} updates, {} env steps", weights.string(),
                      loaded.updates, loaded.env_steps);
  return loaded;
}

}  // namespace buckrl::train
