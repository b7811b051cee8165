// buckrl-actor: one actor process of a distributed training run.

#include <CLI/CLI.hpp>

#include "actor/actor.hpp"
#include "process/cli.hpp"

int main(int argc, char** argv) {
  using namespace buckrl;
  CLI::App app{
      "buckrl-actor: simulates randomized converters and streams transitions to the learner"};
  actor::ActorOptions o;
  process::add_service_options(app, o.service);
  std::string index = "0";
  app.add_option("--actor-index", index,
                 "this actor's index i (its epsilon and seeds depend on it), or auto: the "
                 "learner gives the lowest free one and the actor count")
      ->capture_default_str()
      ->check([](const std::string& v) -> std::string {
        if (v == "auto") return {};
        try {
          std::size_t used = 0;
          const int i = std::stoi(v, &used);
          if (used == v.size() && i >= 0) return {};
        } catch (const std::exception&) {
        }
        return "must be auto or an index >= 0, not " + v;
      });
  app.add_option("--num-actors", o.num_actors, "number of actors N in the run")
      ->capture_default_str();
  double eps = -1;
  app.add_option("--epsilon", eps,
                 "fixed exploration rate (default: Ape-X 0.4^(1 + 7 i / (N - 1)))")
      ->check(process::finite_in(0, 1));
  int envs = 0;
  app.add_option("--envs", envs, "environments in this process (default: env.num_envs)")
      ->check(CLI::Range(1, 65536));
  app.add_option("--batch", o.batch_transitions, "transitions per published batch")
      ->capture_default_str()
      ->check(CLI::Range(1, 1 << 20));
  app.add_option("--max-env-steps", o.max_env_steps,
                 "stop after this many env steps (0 = until stopped)");
  process::add_seconds(app, "--learner-timeout", o.learner_timeout_s,
                       "exit (code 3) after this many seconds without a learner (0 = never)");
  app.add_option("--priority", o.priority,
                 "CPU priority: idle (SCHED_IDLE: a learner sharing the host keeps its CPU), low "
                 "(nice 10) or normal")
      ->capture_default_str()
      ->check(CLI::IsMember({"idle", "low", "normal"}));
  app.add_flag("-q,--quiet", o.quiet, "no log lines");
  if (auto rc = process::parse_cli(app, argc, argv)) return *rc;
  if (eps >= 0) o.epsilon = eps;
  o.ask_index = index == "auto";
  if (!o.ask_index) o.actor_index = std::stoi(index);
  if (envs > 0) o.num_envs = envs;
  o.service.net.security_role = "actor";
  process::install_signal_handlers();
  process::die_with_parent();
  return process::run_guarded("buckrl-actor", [&] { return actor::run_actor(o); });
}
