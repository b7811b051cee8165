// buckrl train: the distributed service on this host (a learner and N actors over DDS), or
// simulator and learner in one process with --local.
#include <fmt/format.h>

#include <ctime>
#include <memory>

#include "config/paths.hpp"
#include "config/run_config.hpp"
#include "process/cli.hpp"
#include "tools/commands.hpp"
#include "tools/launcher.hpp"
#include "train/trainer.hpp"

namespace buckrl::tools {

namespace {

struct TrainArgs {
  bool local = false;
  int actors = 2;
  process::ServiceOptions service;
  std::string config;
  std::string run_dir;
  std::vector<std::string> sets;
  std::string resume;
  bool no_eval = false;
  bool quiet = false;
  std::string actor_priority = "idle";
};

std::string time_stamp() {
  const std::time_t now = std::time(nullptr);
  char stamp[32];
  std::strftime(stamp, sizeof stamp, "%Y%m%d-%H%M%S", std::localtime(&now));
  return stamp;
}

int train_distributed(const TrainArgs& a, const std::string& path, const std::string& run_dir,
                      const std::string& stamp) {
  LaunchOptions lo;
  lo.service = a.service;
  lo.service.config = path;
  lo.service.sets = a.sets;
  if (lo.service.run_id.empty()) lo.service.run_id = "run-" + stamp;
  lo.num_actors = a.actors;
  lo.run_dir = run_dir;
  lo.evaluate = !a.no_eval;
  lo.quiet = a.quiet;
  lo.resume = a.resume;
  lo.actor_priority = a.actor_priority;
  process::install_signal_handlers();
  return launch_training(lo);
}

int train_in_process(const TrainArgs& a, const config::RunConfig& c, const std::string& path,
                     const std::string& run_dir) {
  process::install_signal_handlers();
  train::TrainOptions o;
  o.run_dir = run_dir;
  o.stop = &process::stop_flag();
  o.resume = a.resume;
  o.evaluate = !a.no_eval;
  o.quiet = a.quiet;
  fmt::print(stderr, "buckrl train: config {}, run folder {}\n", path, run_dir);
  const train::TrainSummary s = train::train_local(c, o);
  fmt::print(
      "trained {} env steps, {} updates in {:.1f} s ({:.0f} steps/s, {:.0f} updates/s); "
      "best checkpoint {}\n",
      s.env_steps, s.updates, s.wall_s, s.env_steps_per_s, s.updates_per_s, s.best_checkpoint);
  return 0;
}

int run_train(const TrainArgs& a) {
  const std::string path = a.config.empty() ? config::default_config_path() : a.config;
  const config::RunConfig c = config::load_run_config(path, a.sets);  // refused before anything
  const std::string stamp = time_stamp();
  const std::string run_dir = a.run_dir.empty() ? "runs/" + stamp : a.run_dir;
  return a.local ? train_in_process(a, c, path, run_dir)
                 : train_distributed(a, path, run_dir, stamp);
}

}  // namespace

Handler add_train(CLI::App& tr) {
  auto a = std::make_shared<TrainArgs>();
  tr.add_flag("--local", a->local,
              "simulator and learner in one process (default: learner + actors over DDS)");
  tr.add_option("--actors", a->actors, "actor processes")->capture_default_str();
  a->service.run_id.clear();
  tr.add_option("--run-id", a->service.run_id, "run id (default: run-DATE-TIME)");
  process::add_network_options(tr, a->service,
                               "DDS Security keystore for the learner, the actors and the display");
  tr.add_option("--config", a->config, "run configuration (default: deploy/configs/default.toml)");
  tr.add_option("--run-dir", a->run_dir, "output folder (default: runs/DATE-TIME)");
  tr.add_option("--set", a->sets,
                "override a config key, e.g. --set dqn.lr=1e-4 --set train.total_env_steps=100000");
  tr.add_option("--resume", a->resume, "resume from a checkpoint");
  tr.add_flag("--no-eval", a->no_eval, "skip the final evaluation against the PI");
  tr.add_option("--actor-priority", a->actor_priority,
                "the actors' CPU priority: idle (only CPU nobody else wants: on a busy host "
                "they stall), low (nice 10) or normal")
      ->capture_default_str()
      ->check(CLI::IsMember({"idle", "low", "normal"}));
  tr.add_flag("-q,--quiet", a->quiet, "no progress lines");
  return [a] { return run_train(*a); };
}

}  // namespace buckrl::tools
