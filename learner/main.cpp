// buckrl-learner: the learner process of a distributed training run.
#include <CLI/CLI.hpp>

#include "learner/learner.hpp"
#include "process/cli.hpp"

int main(int argc, char** argv) {
  using namespace buckrl;
  CLI::App app{
      "buckrl-learner: prioritized replay and DQN; ingests actors' transitions, broadcasts "
      "weights"};
  learner::LearnerOptions o;
  process::add_service_options(app, o.service);
  app.add_option("--run-dir", o.run_dir, "checkpoints, config and logs")->capture_default_str();
  app.add_option("--max-transitions", o.max_inserted,
                 "stop when the run holds this many transitions, a resumed checkpoint's "
                 "included (default: train.total_env_steps)");
  app.add_option("--time-limit", o.time_limit_s,
                 "stop after this many seconds (default: train.time_limit_s)")
      ->check(process::finite_in(0, 1e7));
  app.add_option("--publish-every", o.publish_every_updates,
                 "publish online weights every K updates")
      ->capture_default_str()
      ->check(CLI::Range(1, 1'000'000));
  process::add_seconds(app, "--publish-interval", o.publish_interval_s,
                       "publish weights at most once per this many seconds (0 = every K updates)");
  process::add_seconds(app, "--eval-every", o.eval_every_s,
                       "seconds between evaluations on paper-900w (0 = off)");
  app.add_option("--expect-actors", o.expected_actors,
                 "actors the epsilons of handed-out indices are spread over (--actor-index auto)")
      ->capture_default_str()
      ->check(CLI::Range(1, 1024));
  app.add_option("--resume", o.resume, "resume from a checkpoint");
  app.add_flag("--final-report", o.final_report,
               "when the budget is reached, score best.ckpt beside the PI into eval/ and "
               "report.txt");
  app.add_flag("-q,--quiet", o.quiet, "no log lines");
  if (auto rc = process::parse_cli(app, argc, argv)) return *rc;
  o.service.net.security_role = "learner";
  process::install_signal_handlers();
  process::die_with_parent();
  return process::run_guarded("buckrl-learner", [&] { return learner::run_learner(o); });
}
