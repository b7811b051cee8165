#include "train/trainer.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <limits>
#include <stdexcept>

#include "rl/checkpoint.hpp"
#include "rl/collector.hpp"
#include "rl/converter_env.hpp"
#include "rl/mdp.hpp"
#include "train/run_folder.hpp"
#include "util/seeds.hpp"

namespace buckrl::train {

rl::LearnerCoreConfig learner_core_config(const config::RunConfig& c) {
  rl::LearnerCoreConfig l;
  l.dqn = c.dqn;
  l.replay = c.replay;
  l.replay_seed = util::replay_seed(c.seed);
  l.batch_size = c.train.batch_size;
  l.updates_per_insert = c.train.updates_per_insert;
  l.min_replay = c.train.min_replay;
  return l;
}

namespace {

using Clock = std::chrono::steady_clock;

/// One local training run: collector -> learner core, in one thread.
class LocalTrainer {
 public:
  LocalTrainer(const config::RunConfig& c, const TrainOptions& o)
      : c_(c),
        o_(o),
        actions_(c.actions),
        core_(learner_core_config(c), rl::make_critic(config::architecture(c), actions_.features(),
                                                      util::critic_seed(c.seed))),
        resumed_steps_(resume()),
        seeds_(util::local_seeds(c.seed, resumed_steps_)),
        env_(c.env, c.observation, c.reward, actions_, c.plant, c.randomize, c.vref_v,
             seeds_.env_base, rl::with_seed(c.platform, c.platform.seed + seeds_.env_base)),
        collector_(env_, c.dqn.n_step, c.dqn.gamma, seeds_.exploration),
        folder_(c, o.run_dir, core_.dqn().updates()),
        env_steps_(resumed_steps_),
        last_log_steps_(resumed_steps_),
        last_log_updates_(core_.dqn().updates()) {}

  TrainSummary run() {
    while (env_steps_ < c_.train.total_env_steps) {
      if (o_.stop && o_.stop->load()) break;
      if (c_.train.time_limit_s > 0.0 && elapsed() > c_.train.time_limit_s) break;
      step();
      if (env_steps_ - last_log_steps_ >= c_.train.log_every_steps ||
          env_steps_ >= c_.train.total_env_steps)
        log_progress();
    }
    folder_.finish(core_, env_steps_);
    return summary();
  }

 private:
  double elapsed() const { return std::chrono::duration<double>(Clock::now() - t0_).count(); }

  std::uint64_t resume() {
    if (o_.resume.empty()) return 0;
    std::string note;
    const rl::CheckpointMeta m = resume_from(o_.resume, core_, note);
    if (!o_.quiet) fmt::print(stderr, "resumed {}\n", note);
    return m.env_steps;
  }

  double epsilon() const {
    const auto& t = c_.train;
    if (t.epsilon_decay_steps == 0) return t.epsilon_end;
    const double f = std::min(1.0, static_cast<double>(env_steps_) / t.epsilon_decay_steps);
    return t.epsilon_start + f * (t.epsilon_end - t.epsilon_start);
  }

  // One step of every lane, its transitions into the replay, and as many updates as they paid
  // for once the replay is warm (rl::RateLimiter).
  void step() {
    eps_ = epsilon();
    const rl::CollectedStep& got = collector_.step(core_.dqn().online(), eps_);
    for (int k = 0; k < got.size; ++k)
      if (const Status s = core_.insert(got.view(k)); !s.ok())
        throw std::runtime_error("replay insert: " + s.message());
    env_steps_ = resumed_steps_ + collector_.env_steps();
    const Status st = core_.train(std::numeric_limits<int>::max(),
                                  [&](std::uint64_t) { folder_.after_update(core_, env_steps_); });
    if (!st.ok()) throw std::runtime_error(st.message());
  }

  void log_progress() {
    const double now = elapsed();
    const double dt = std::max(now - last_log_t_, 1e-9);
    const std::uint64_t updates = core_.dqn().updates();
    CurvesRow row{env_steps_,
                  updates,
                  collector_.episodes(),
                  core_.replay().size(),
                  now,
                  (env_steps_ - last_log_steps_) / dt,
                  (updates - last_log_updates_) / dt,
                  core_.take_means(),
                  collector_.mean_return(),
                  eps_};
    folder_.append_curves(row);
    if (!o_.quiet)
      fmt::print(stderr,
                 "[{:7.1f}s] steps {:>9}  {:>8.0f} steps/s  updates {:>7} ({:>6.0f}/s)  loss "
                 "{:9.3g}  Q {:8.3f}  return {:9.2f}  eps {:.3f}  replay {}\n",
                 now, env_steps_, row.env_steps_per_s, updates, row.updates_per_s, row.means.loss,
                 row.means.mean_q, row.mean_return, eps_, row.replay_size);
    last_mean_return_ = row.mean_return;
    last_log_steps_ = env_steps_;
    last_log_t_ = now;
    last_log_updates_ = updates;
  }

  TrainSummary summary() const {
    TrainSummary s;
    s.env_steps = env_steps_;
    s.updates = core_.dqn().updates();
    s.wall_s = elapsed();
    s.env_steps_per_s = s.env_steps / std::max(s.wall_s, 1e-9);
    s.updates_per_s = s.updates / std::max(s.wall_s, 1e-9);
    s.last_mean_return = last_mean_return_;
    s.episodes = collector_.episodes();
    s.checkpoint = folder_.checkpoint_path();
    s.best_checkpoint = folder_.best_checkpoint();
    s.best_validation_score = folder_.best_score();
    return s;
  }

  const config::RunConfig& c_;
  const TrainOptions& o_;
  const Clock::time_point t0_ = Clock::now();
  const rl::ActionSpace actions_;
  rl::LearnerCore core_;
  const std::uint64_t resumed_steps_;
  const util::ProcessSeeds seeds_;
  rl::ConverterEnv env_;
  rl::ExperienceCollector collector_;
  RunFolder folder_;
  std::uint64_t env_steps_, last_log_steps_, last_log_updates_;
  double last_log_t_ = 0.0, eps_ = 0.0, last_mean_return_ = 0.0;
};

}  // namespace

TrainSummary train_local(const config::RunConfig& c, const TrainOptions& o) {
  TrainSummary sum = LocalTrainer(c, o).run();
  if (o.evaluate && !o.eval_scenarios.empty()) {
    const std::string dir = (std::filesystem::path(o.run_dir) / "eval").string();
    const FinalReport report = evaluate_against_pi(sum.best_checkpoint, o.eval_scenarios, dir);
    if (!o.quiet) fmt::print("{}", report.short_text(dir));
  }
  return sum;
}

}  // namespace buckrl::train
