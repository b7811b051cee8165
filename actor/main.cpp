// buckrl-actor: one actor process of a distributed training run.
#include <fmt/format.h>

#include <CLI/CLI.hpp>

#include "actor/actor.hpp"
#include "config/toml_reader.hpp"
#include "rl/checkpoint.hpp"
#include "service/cli.hpp"
#include "transport/dds.hpp"

int main(int argc, char** argv) {
  using namespace buckrl;
  CLI::App app{
      "buckrl-actor: simulates randomized converters and streams transitions to the learner"};
  actor::ActorOptions o;
  service::add_service_options(app, o.service);
  app.add_option("--actor-index", o.actor_index,
                 "this actor's index i (its epsilon and seeds depend on it)")
      ->capture_default_str();
  app.add_option("--num-actors", o.num_actors, "number of actors N in the run")
      ->capture_default_str();
  double eps = -1;
  app.add_option("--epsilon", eps,
                 "fixed exploration rate (default: Ape-X 0.4^(1 + 7 i / (N - 1)))");
  int envs = 0;
  app.add_option("--envs", envs, "environments in this process (default: env.num_envs)");
  app.add_option("--batch", o.batch_transitions, "transitions per published batch")
      ->capture_default_str();
  app.add_option("--max-env-steps", o.max_env_steps,
                 "stop after this many env steps (0 = until stopped)");
  app.add_flag("-q,--quiet", o.quiet, "no log lines");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  if (eps >= 0) o.epsilon = eps;
  if (envs > 0) o.num_envs = envs;
  if (o.batch_transitions < 1) {
    fmt::print(stderr, "buckrl-actor: --batch must be >= 1\n");
    return 2;
  }
  service::install_signal_handlers();
  return service::run_guarded("buckrl-actor", [&] { return actor::run_actor(o); });
}
